/* Host test of the dsPIC30F4011 HAL's register arithmetic and of the XC16 multiply path.
 *
 * The registers are plain variables (dspic30f4011_regs.h); this program drives the HAL
 * and prints every register it set, one `NAME=value` per line, for tests/test_firmware.py
 * to check against the datasheet's formulas. It also checks CPG_MULQ's XC16 branch
 * (32x32 from 16x16 partial products) against int64 on pseudo-random operands and prints
 * the mismatch count. Built with:
 *   cc -std=c99 -Wall -Wextra -Werror -I../hal -I../core dspic_hal_host_test.c ../hal/hal_dspic30f4011.c
 */
#include <stdio.h>
#include <stdint.h>

#include "hal.h"
#include "dspic30f4011_regs.h"

/* XC16's one-cycle multiplies, as the compiler documents them */
#define __builtin_mulss(a, b) ((int32_t)(int16_t)(a) * (int32_t)(int16_t)(b))
#define __builtin_mulsu(a, b) ((int32_t)(int16_t)(a) * (int32_t)(uint16_t)(b))
#define __builtin_muluu(a, b) ((uint32_t)(uint16_t)(a) * (uint32_t)(uint16_t)(b))
#define CPG_EMULATE_XC16_MUL 1
#include "cpg_fixed.h"

#define DSPIC_DEFINE(name) volatile uint16_t name;
DSPIC_REGISTERS(DSPIC_DEFINE)

uint16_t dspic_pr2_value(void);
uint16_t dspic_ocrs_value(uint16_t pulse_us);
uint16_t dspic_u1brg_value(uint32_t baud);

static unsigned waits;
/* the hardware's part: conversions finish, the timer period elapses */
void dspic_wait_hook(void)
{
    ++waits;
    ADCON1 |= 0x0001u;
    IFS0 |= 0x0040u;
}

#define SHOW(name) printf(#name "=%u\n", (unsigned)(name))

int main(void)
{
    static const uint16_t pulses[4] = {1000u, 1250u, 1500u, 2000u};
    uint32_t seed = 12345u, bad = 0;
    int k;
    hal_init();
    SHOW(T2CON); SHOW(PR2); SHOW(OC1CON); SHOW(OC2CON); SHOW(OC3CON); SHOW(OC4CON);
    SHOW(OC1RS); SHOW(U1BRG); SHOW(U1MODE); SHOW(U1STA); SHOW(ADCON1); SHOW(ADCON2); SHOW(ADCON3); SHOW(ADPCFG);
    for (k = 0; k < 4; ++k)
        hal_servo_write_us((uint8_t)k, pulses[k]);
    SHOW(OC1RS); SHOW(OC2RS); SHOW(OC3RS); SHOW(OC4RS);
    for (k = 0; k < 4; ++k) {
        ADCBUF0 = (uint16_t)(0xF000u | (100u * (unsigned)k + 7u));   /* junk above bit 9 must be masked */
        unsigned value = hal_adc_read((uint8_t)k);
        printf("adc%d=%u ADCHS=%u\n", k, value, (unsigned)ADCHS);
    }
    IFS0 = 0;
    hal_tick_wait();
    printf("tick_waits=%u IFS0=%u\n", waits > 0 ? 1u : 0u, (unsigned)IFS0);
    printf("ocrs_max=%u\n", (unsigned)dspic_ocrs_value(2500u));
    for (k = 0; k < 200000; ++k) {
        int32_t a, b;
        int s = 1 + k % 40;
        seed = seed * 1664525u + 1013904223u;
        a = (int32_t)seed;
        seed = seed * 1664525u + 1013904223u;
        b = (int32_t)(seed >> (k % 17));
        if (k % 5 == 0)
            b = -b;
        if (CPG_MUL64(a, b) != (int64_t)a * (int64_t)b)
            ++bad;
        if (CPG_MULQ(a, b, s) != (int32_t)((((int64_t)a * (int64_t)b) + ((int64_t)1 << (s - 1))) >> s))
            ++bad;
        s = 1 + k % 62;   /* the AVR's 16x16 form, every shift */
        if (cpg_mulq_16x16(a, b, (uint8_t)s) != (int32_t)((((int64_t)a * (int64_t)b) + ((int64_t)1 << (s - 1))) >> s))
            ++bad;
    }
    printf("mul_mismatches=%u\n", (unsigned)bad);
    return 0;
}
