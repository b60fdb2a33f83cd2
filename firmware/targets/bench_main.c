/* Budget firmware for the emulated targets: run the controller and time every tick.
 *
 * Prints one line:  ticks=N sum=S max=M first=F check=C spikes=K
 * S, M, F: the target's counter units for the tick work (cpg_tick + servo writes) in
 * total, in the worst tick and in the first tick; C: a checksum of every tick's Q16
 * commands and K: the spike count, so a run can be checked against the host build
 * (the fixed-point core is integer-exact on every target). The counter is the
 * target's (bench_target.h): QEMU's icount-driven timer on the Cortex-M3, cycles on
 * the AVR. A controller with sensor inputs also gets a sample every tick (cpg_inputs, timed).
 */
#include "cpg_core.h"
#include "hal.h"
#include "bench_target.h"

#ifndef BENCH_TICKS
#define BENCH_TICKS 250
#endif

static char *put_u64(char *p, uint64_t x)
{
    char buf[24];
    int n = 0;
    do {
        buf[n++] = (char)('0' + (int)(x % 10u));
        x /= 10u;
    } while (x);
    while (n)
        *p++ = buf[--n];
    return p;
}

static char *put_str(char *p, const char *s)
{
    while (*s)
        *p++ = *s++;
    return p;
}

static cpg_state_t state;
static cpg_tick_out_t out;

int main(void)
{
    uint64_t sum = 0, first = 0, spikes = 0;
    uint32_t worst = 0, check = 0;
    uint16_t i;
    uint8_t j, k, b;
    char line[160], *p = line;
    bench_init();
    hal_init();
    cpg_init(&state);
#if CPG_N_INPUTS > 0
    cpg_level_t level[CPG_N_INPUTS];
    uint8_t present[CPG_N_INPUTS];
#endif
    for (i = 0; i < BENCH_TICKS; ++i) {
        uint32_t t0, dt;
#if CPG_N_INPUTS > 0
        /* a sensor sample every tick, timed with the tick: every input reads a square wave of
         * 0 and 1 (a switch closing every 5 ticks; an angle, the drive), so the pulses fire */
        for (j = 0; j < CPG_N_INPUTS; ++j) {
            present[j] = 1;
#if defined(CPG_FORMAT_FIXED)
            level[j] = (int32_t)((i / 5u) & 1u) << 16;
#else
            level[j] = (cpg_level_t)((i / 5u) & 1u);
#endif
        }
#endif
        t0 = bench_now();
#if CPG_N_INPUTS > 0
        cpg_inputs(&state, level, present);
#endif
        cpg_tick(&state, &out);
        for (j = 0; j < CPG_N_JOINTS; ++j)
            hal_servo_write_us(cpg_servo_channel[j], out.pulse_us[j]);
        dt = bench_elapsed(t0, bench_now());
        sum += dt;
        if (i == 0)
            first = dt;
        if (dt > worst)
            worst = dt;
        for (j = 0; j < CPG_N_JOINTS; ++j)
            check = check * 31u + (uint32_t)out.command_q16[j];
        for (k = 0; k < CPG_STEPS_PER_TICK; ++k)
            for (b = 0; b < CPG_SPIKE_BYTES; ++b) {
                uint8_t bits = out.spikes[k][b];
                while (bits) {
                    spikes += bits & 1u;
                    bits >>= 1;
                }
            }
    }
    p = put_str(p, "ticks=");
    p = put_u64(p, BENCH_TICKS);
    p = put_str(p, " sum=");
    p = put_u64(p, sum);
    p = put_str(p, " max=");
    p = put_u64(p, worst);
    p = put_str(p, " first=");
    p = put_u64(p, first);
    p = put_str(p, " check=");
    p = put_u64(p, check);
    p = put_str(p, " spikes=");
    p = put_u64(p, spikes);
    p = put_str(p, " saturations=");   /* the fixed build's count of saturated adds/products (cpg_fixed.h) */
#if defined(CPG_FORMAT_FIXED)
    p = put_u64(p, state.saturations);
#else
    p = put_u64(p, 0);
#endif
    p = put_str(p, "\n");
    *p = 0;
    bench_print(line);
    bench_exit(0);
    return 0;
}
