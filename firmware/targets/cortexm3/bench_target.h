/* Cortex-M3 (QEMU mps2-an385) bench counter and output: APB timer0 driven by -icount. */
#ifndef BENCH_TARGET_H
#define BENCH_TARGET_H
#include <stdint.h>

#define TIMER0_CTRL (*(volatile uint32_t *)0x40000000u)
#define TIMER0_VALUE (*(volatile uint32_t *)0x40000004u)
#define TIMER0_RELOAD (*(volatile uint32_t *)0x40000008u)

static inline void bench_init(void)
{
    TIMER0_RELOAD = 0xFFFFFFFFu;
    TIMER0_VALUE = 0xFFFFFFFFu;
    TIMER0_CTRL = 1u;
}
static inline uint32_t bench_now(void) { return TIMER0_VALUE; }
/* a down counter: elapsed timer ticks (25 MHz of icount time) */
static inline uint32_t bench_elapsed(uint32_t t0, uint32_t t1) { return t0 - t1; }

static inline int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}
static inline void bench_print(const char *s) { semihost(0x04, s); }
static inline void bench_exit(int code)
{
    static uint32_t block[2];
    block[0] = 0x20026u;   /* ADP_Stopped_ApplicationExit */
    block[1] = (uint32_t)code;
    semihost(0x20, block);
    for (;;) {
    }
}
#endif
