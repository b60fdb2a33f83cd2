/* Integer servo model (Q16.16 degrees): cheap on the Cortex-M3 (no soft float in the virtual
   plant, so the emulation keeps real time) and reproducible bit for bit by the Python oracle
   (cpg/hardware/servo_model.py). Divisions truncate toward zero; >> on negatives is arithmetic. */
#include "servo_model.h"
#include "../link/protocol.h"
#include "virtual_config.h"

#define Q16 65536
static const int32_t slew_step_q16[LINK_JOINTS] = VIRT_SLEW_STEP_Q16;  /* deg per sub-step */
static const int32_t cal_gain_q16[LINK_JOINTS] = VIRT_CAL_GAIN_Q16;
static const int32_t cal_offset_q16[LINK_JOINTS] = VIRT_CAL_OFFSET_Q16;
static const int32_t neutral_q16[LINK_JOINTS] = {0, 135 * Q16, 0, 135 * Q16};
static int32_t position_q16[LINK_JOINTS], target_q16[LINK_JOINTS];
static uint32_t carry_us;

void servo_model_set_pulse(uint8_t j, uint16_t pulse_us)
{
    int32_t commanded = neutral_q16[j] + ((int32_t)pulse_us - LINK_PULSE_CENTRE_US) * Q16 / LINK_PULSE_US_PER_DEG;
    target_q16[j] = (int32_t)(((int64_t)cal_gain_q16[j] * commanded) >> 16) + cal_offset_q16[j];
}

void servo_model_init(void)
{
    for (uint8_t j = 0; j < LINK_JOINTS; j++) {
        servo_model_set_pulse(j, (uint16_t)(LINK_PULSE_CENTRE_US + ((j % 2) ? 450 : 0)));  /* straight legs */
        position_q16[j] = target_q16[j];
    }
    carry_us = 0;
}

/* Fixed sub-steps of VIRT_STEP_US: a first-order lag whose speed is capped at the slew rate. */
void servo_model_advance_us(uint32_t dt_us)
{
    carry_us += dt_us;
    while (carry_us >= VIRT_STEP_US) {
        carry_us -= VIRT_STEP_US;
        for (uint8_t j = 0; j < LINK_JOINTS; j++) {
            int32_t move = (int32_t)(((int64_t)(target_q16[j] - position_q16[j]) * VIRT_LAG_GAIN_Q16) >> 16);
            if (move > slew_step_q16[j])
                move = slew_step_q16[j];
            if (move < -slew_step_q16[j])
                move = -slew_step_q16[j];
            position_q16[j] += move;
        }
    }
}

uint16_t servo_model_adc(uint8_t j)
{
    int64_t counts_q16 = (int64_t)(position_q16[j] - neutral_q16[j]) * LINK_ADC_MAX / LINK_ADC_SPAN_DEG;
    int32_t counts = LINK_ADC_CENTRE + (int32_t)((counts_q16 + Q16 / 2) >> 16);
    if (counts < 0)
        return 0;
    if (counts > LINK_ADC_MAX)
        return LINK_ADC_MAX;
    return (uint16_t)counts;
}
