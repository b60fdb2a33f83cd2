/* The virtual RedBot's servos: pulse -> (calibration error) -> slew-limited first-order lag -> 10-bit ADC.
   Parameters come from the generated virtual_config.h (cpg/hardware/virtual.py writes it from
   data/thesis/table01_servos.csv and the config's hardware.virtual section). */
#ifndef VIRTUAL_SERVO_MODEL_H
#define VIRTUAL_SERVO_MODEL_H
#include <stdint.h>

void servo_model_init(void);
void servo_model_set_pulse(uint8_t joint, uint16_t pulse_us);
void servo_model_advance_us(uint32_t dt_us);
uint16_t servo_model_adc(uint8_t joint);

#endif
