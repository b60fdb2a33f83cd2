/* What a sensor reading stands for, in the firmware: the C transcription of the host's one definition,
   cpg.robot.servos.adc_to_deg (docs/protocol.md, "Angles, pulses, potentiometers"):
       angle = neutral + (adc - LINK_ADC_CENTRE) x LINK_ADC_SPAN_DEG / LINK_ADC_MAX
   in double (the same operations in the same order as the Python: identical bits) and in Q16.16
   (the nearest Q16.16 value, integer arithmetic only), and the link's register levels (switch bits,
   the drive in Q16.16). tests/test_firmware_inputs.py checks every count of every joint against
   the Python. */
#ifndef LINK_SENSORS_H
#define LINK_SENSORS_H
#include <stdint.h>
#include "protocol.h"

/* One tick's readings as the link took them (before any delay). */
typedef struct {
    uint16_t adc[LINK_JOINTS];           /* 10-bit counts, read at the start of the tick */
    int16_t neutral_cdeg[LINK_JOINTS];   /* the joint angle at ADC LINK_ADC_CENTRE (SET_PARAM 0x40 + j) */
    uint8_t switches;                    /* bit 0 left foot, 1 right foot, 2 left shin, 3 right shin */
    int32_t drive_q16;                   /* the drive register (SET_DRIVE), Q16.16 */
} link_sensors_t;

/* Input sources of a controller's inputs (core_map.h: LINK_CORE_INPUT_SOURCE, one per input). */
#define LINK_SRC_SWITCH(bit) (bit)               /* 0..3: a switch bit: level 0 or 1 */
#define LINK_SRC_ANGLE(joint) (0x10 + (joint))   /* a joint's potentiometer: degrees */
#define LINK_SRC_DRIVE 0x20                      /* the drive register */

static inline double link_adc_deg(int16_t neutral_cdeg, uint16_t adc)
{
    return (double)neutral_cdeg / 100.0 + (double)((int32_t)adc - LINK_ADC_CENTRE) * ((double)LINK_ADC_SPAN_DEG / LINK_ADC_MAX);
}

static inline int32_t link_adc_q16(int16_t neutral_cdeg, uint16_t adc)
{
    /* (neutral_cdeg / 100 + (adc - centre) x span / max) x 65536, rounded to nearest (half away from 0) */
    const int64_t den = 100 * (int64_t)LINK_ADC_MAX;
    int64_t num = ((int64_t)neutral_cdeg * LINK_ADC_MAX + ((int64_t)adc - LINK_ADC_CENTRE) * LINK_ADC_SPAN_DEG * 100) * 65536;
    return (int32_t)(num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den));
}

#endif
