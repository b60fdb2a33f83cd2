#include "servo_model.h"
#include "../link/protocol.h"
#include "virtual_config.h"

static const float slew_deg_per_s[LINK_JOINTS] = VIRT_SLEW_DEG_PER_S;
static const float cal_gain[LINK_JOINTS] = VIRT_CAL_GAIN;
static const float cal_offset_deg[LINK_JOINTS] = VIRT_CAL_OFFSET_DEG;
static const float neutral_deg[LINK_JOINTS] = {0.0f, 135.0f, 0.0f, 135.0f};
static float position_deg[LINK_JOINTS], target_deg[LINK_JOINTS];
static uint32_t carry_us;

void servo_model_set_pulse(uint8_t j, uint16_t pulse_us)
{
    float commanded = neutral_deg[j] + ((float)pulse_us - LINK_PULSE_CENTRE_US) / LINK_PULSE_US_PER_DEG;
    target_deg[j] = cal_gain[j] * commanded + cal_offset_deg[j];
}

void servo_model_init(void)
{
    for (uint8_t j = 0; j < LINK_JOINTS; j++) {
        servo_model_set_pulse(j, (uint16_t)(LINK_PULSE_CENTRE_US + ((j % 2) ? 450 : 0)));  /* straight legs */
        position_deg[j] = target_deg[j];
    }
    carry_us = 0;
}

/* Fixed sub-steps of VIRT_STEP_US, so a late tick integrates the same physics. */
void servo_model_advance_us(uint32_t dt_us)
{
    const float step_s = VIRT_STEP_US * 1e-6f, gain = step_s / VIRT_LAG_S;
    carry_us += dt_us;
    while (carry_us >= VIRT_STEP_US) {
        carry_us -= VIRT_STEP_US;
        for (uint8_t j = 0; j < LINK_JOINTS; j++) {
            /* first-order lag, its speed capped at the no-load slew rate */
            float move = (target_deg[j] - position_deg[j]) * gain, cap = slew_deg_per_s[j] * step_s;
            if (move > cap)
                move = cap;
            if (move < -cap)
                move = -cap;
            position_deg[j] += move;
        }
    }
}

uint16_t servo_model_adc(uint8_t j)
{
    float counts = LINK_ADC_CENTRE + (position_deg[j] - neutral_deg[j]) * (LINK_ADC_MAX / (float)LINK_ADC_SPAN_DEG);
    if (counts < 0.0f)
        return 0;
    if (counts > LINK_ADC_MAX)
        return LINK_ADC_MAX;
    return (uint16_t)(counts + 0.5f);
}
