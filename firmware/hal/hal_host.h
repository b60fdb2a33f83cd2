/* Host-only extras of the host HAL (a virtual robot's view of the hardware). */
#ifndef CPG_HAL_HOST_H
#define CPG_HAL_HOST_H
#include <stdint.h>

#define HAL_HOST_CHANNELS 8
extern uint16_t hal_host_pulse_us[HAL_HOST_CHANNELS];  /* last pulse per servo channel */
extern uint16_t hal_host_adc[HAL_HOST_CHANNELS];       /* what hal_adc_read returns */
extern uint32_t hal_host_ticks;                        /* hal_tick_wait calls */
void hal_host_uart_fds(int in_fd, int out_fd);         /* -1 = not connected */
void hal_host_realtime(int on);                        /* 1: hal_tick_wait sleeps to the next 20 ms boundary */

#endif
