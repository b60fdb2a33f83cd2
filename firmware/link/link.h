/* The robot side of the serial link: frame receiver, command dispatcher, 50 Hz tick, watchdog.
   A target supplies the HAL below (UART out, servo pulses, ADC) and calls link_rx_byte for every
   received byte and link_tick every 20 ms. */
#ifndef LINK_LINK_H
#define LINK_LINK_H
#include <stddef.h>
#include <stdint.h>
#include "protocol.h"
#include "sensors.h"

/* HAL, implemented per target (the same signatures as firmware/hal/hal.h). */
size_t hal_uart_write(const uint8_t *data, size_t n);
void hal_servo_write_us(uint8_t joint, uint16_t pulse_us);
uint16_t hal_adc_read(uint8_t joint);
/* The switches (bit 0 left foot, 1 right foot, 2 left shin, 3 right shin; 1 = closed), read once per tick.
   Optional: link.c has a weak default (no switches, 0) for targets without them. */
uint8_t hal_switches_read(void);

/* The on-chip CPG (firmware/virtual/core_link.c over the exported core, or no_core.c), see firmware/link/README.md. */
int link_core_neurons(void);    /* 0: no on-chip CPG */
void link_core_reset(void);     /* START: the active parameter set from its start-up state, the delay line empty */
/* One tick: the readings taken at its start (`now`) -> commands, spikes; 1 when a LOAD_PARAMS took effect
   after this tick (its set commands the next one). */
int link_core_tick(const link_sensors_t *now, int16_t cmd_centideg[LINK_JOINTS], uint64_t *spike_bits);
/* LOAD_PARAMS: 0, or the ERR_ code refusing it (no such set, another set's id, no CPG). */
int link_core_load(uint8_t slot, uint32_t id, uint8_t running);
uint8_t link_core_slot(void);   /* the parameter set in use */
void link_core_init(void);      /* at boot: parameter set 0, nothing pending */

void link_init(const char *target_name);
void link_rx_byte(uint8_t byte);
/* One servo tick. late_us: how late this tick started; skipped: ticks missed since the last
   call (firmware overruns; counted, and the tick counter jumps by them). */
void link_tick(uint16_t late_us, uint16_t skipped);
/* The state now (enum link_state: STATE_IDLE before START and after a stop, STATE_TABLE, STATE_CPG): what a
   virtual robot's external plant hears beside the pulses (firmware/virtual/host_main.c, "P" line). */
uint8_t link_state(void);

/* For tests and targets: the newest and oldest protocol versions spoken (host builds may override them). */
extern uint16_t link_announced_version, link_min_version;

#endif
