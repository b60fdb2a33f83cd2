/* The robot firmware's main loop on any target with a HAL: one controller tick per 20 ms.
 *
 * The network runs on the chip from the controller's start-up state; the serial link
 * (firmware/link/, issue 11) adds commands, telemetry and table playback around this loop.
 * For the dsPIC30F4011 this is the file XC16 builds (docs/firmware.md).
 */
#include "cpg_core.h"
#include "hal.h"

#if defined(__XC16__)
/* 7.3728 MHz crystal with PLL x16 (FCY = 29.4912 MIPS), no watchdog: not verified here (no XC16) */
_FOSC(CSW_FSCM_OFF & XT_PLL16);
_FWDT(WDT_OFF);
#endif

static cpg_state_t state;
static cpg_tick_out_t out;

int main(void)
{
    uint8_t j;
    hal_init();
    cpg_init(&state);
    for (;;) {
        hal_tick_wait();
        cpg_tick(&state, &out);
        for (j = 0; j < CPG_N_JOINTS; ++j)
            hal_servo_write_us(cpg_servo_channel[j], out.pulse_us[j]);
    }
}
