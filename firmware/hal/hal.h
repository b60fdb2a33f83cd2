/* Hardware abstraction of the controller firmware: the few things a tick needs.
 *
 * One implementation per target (hal_host.c, hal_cortexm3.c, hal_avr.c,
 * hal_dspic30f4011.c). Channels are the controller's joint order; the dsPIC port maps
 * them to the pins of the thesis' table03 (OC1..OC4, AN2..AN5).
 */
#ifndef CPG_HAL_H
#define CPG_HAL_H

#include <stddef.h>
#include <stdint.h>

#define HAL_TICK_US 20000u   /* servo period: one controller tick */
#define HAL_UART_BAUD 115200u

/* Clocks, servo PWM at HAL_TICK_US, ADC, UART, tick timer. */
void hal_init(void);
/* Pulse width (us) of servo `channel` from the next PWM period on. */
void hal_servo_write_us(uint8_t channel, uint16_t pulse_us);
/* One conversion of angle sensor `channel` (0..1023, 10 bits). */
uint16_t hal_adc_read(uint8_t channel);
/* Queue bytes for the UART; returns how many were accepted. */
size_t hal_uart_write(const uint8_t *data, size_t n);
/* Bytes received since the last call (at most `max`); returns how many. */
size_t hal_uart_read(uint8_t *data, size_t max);
/* The foot and shin switches: bit 0 left foot, 1 right foot, 2 left shin, 3 right shin (1 = closed).
 * Optional: the link (firmware/link/link.c) has a weak default for targets without switches (all open). */
uint8_t hal_switches_read(void);
/* Block until the next tick boundary (every HAL_TICK_US). */
void hal_tick_wait(void);

#endif /* CPG_HAL_H */
