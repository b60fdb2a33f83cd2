/* ATmega2560 (simavr) bench counter: Timer5 at F_CPU, overflows counted in software. */
#ifndef BENCH_TARGET_H
#define BENCH_TARGET_H
#include <stdint.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

extern volatile uint16_t bench_overflows;

static inline void bench_init(void)
{
    TCCR5A = 0;
    TCNT5 = 0;
    TIFR5 = (uint8_t)(1u << TOV5);
    TIMSK5 = (uint8_t)(1u << TOIE5);
    TCCR5B = (uint8_t)(1u << CS50);   /* clk/1: one count per cycle */
    sei();
}
static inline uint32_t bench_now(void)
{
    uint16_t hi, lo;
    uint8_t sreg = SREG;
    cli();
    lo = TCNT5;
    hi = bench_overflows;
    if ((TIFR5 & (1u << TOV5)) && lo < 0x8000u)
        ++hi;   /* overflowed since interrupts were disabled */
    SREG = sreg;
    return ((uint32_t)hi << 16) | lo;
}
static inline uint32_t bench_elapsed(uint32_t t0, uint32_t t1) { return t1 - t0; }
static inline void bench_print(const char *s)
{
    while (*s) {
        while (!(UCSR0A & (1u << UDRE0))) {
        }
        UDR0 = (uint8_t)*s++;
    }
}
static inline void bench_exit(int code)
{
    (void)code;
    cli();
    sleep_enable();
    sleep_cpu();   /* simavr ends the run: sleeping with interrupts off */
}
#endif
