/* Timer5 overflow count of the AVR bench counter. */
#include <avr/interrupt.h>
#include <stdint.h>

volatile uint16_t bench_overflows;

ISR(TIMER5_OVF_vect) { ++bench_overflows; }
