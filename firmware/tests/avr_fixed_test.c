/* Test program for firmware/core/cpg_fixed_avr.S under simavr (tests/test_firmware_avr.py).
 *
 * Runs every multiply entry (shifts 24, 30, 32; all 16 byte products, _n1, _n2) and the
 * neuron step on the vectors of avr_fixed_vectors.h, which the test writes (the expected
 * values stay on the Python side), and prints one result per line as 8 hex digits ("m" for
 * a product, "v"/"g"/"s" for a neuron step's v', G' and saturation count), then "cycles <what> <n>" lines: Timer1 at
 * clk/1 around single calls, the C definition's int64 form among them for comparison.
 * Build (the test does): avr-gcc -mmcu=atmega2560 -O2 -std=c99 -I<vectors> -I../core
 *     avr_fixed_test.c ../core/cpg_fixed_avr.S
 */
#include <stdint.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>

#include "cpg_fixed.h"
/* MUL_N, mul_a[], mul_b[], mul_op[] (op = 3 * shift index + entry); NEURON_N, neuron_k[],
 * neuron_vgi[][3]; cpg_q_w_table[] */
#include "avr_fixed_vectors.h"

void cpg_avr_neuron_step(const cpg_neuron_q_t *k, int32_t *pv, int32_t *pg, int32_t inp);

/* what cpg_core.c defines for the assembly: its saturation count and the C step of its slow path */
uint16_t cpg_sat_events;
void cpg_neuron_step_e(const cpg_neuron_q_t *k, int32_t *pv, int32_t *pg, int32_t e)
{
    cpg_neuron_step_sat(k, pv, pg, e);
}

static void put_char(char c)
{
    while (!(UCSR0A & (1u << UDRE0))) {
    }
    UDR0 = (uint8_t)c;
}

static void put_str(const char *s)
{
    while (*s)
        put_char(*s++);
}

static void put_hex(char tag, uint32_t x)
{
    int8_t k;
    put_char(tag);
    put_char(' ');
    for (k = 28; k >= 0; k -= 4)
        put_char("0123456789abcdef"[(x >> k) & 15u]);
    put_char('\n');
}

static void put_dec(uint16_t x)
{
    char buf[6];
    uint8_t n = 0;
    do {
        buf[n++] = (char)('0' + x % 10u);
        x /= 10u;
    } while (x);
    while (n)
        put_char(buf[--n]);
}

static int32_t mul(uint8_t op, int32_t a, int32_t b)
{
    switch (op) {
    case 0: return CPG_MULQ(a, b, 24);
    case 1: return CPG_MULQ_N1(a, b, 24);
    case 2: return CPG_MULQ_N2(a, b, 24);
    case 3: return CPG_MULQ(a, b, 30);
    case 4: return CPG_MULQ_N1(a, b, 30);
    case 5: return CPG_MULQ_N2(a, b, 30);
    case 6: return CPG_MULQ(a, b, 32);
    case 7: return CPG_MULQ_N1(a, b, 32);
    default: return CPG_MULQ_N2(a, b, 32);
    }
}

/* operands the compiler cannot see through (volatile reads order the work between the timer reads) */
volatile int32_t va = -123456789L, vb = 987654321L, vn1 = 5282537L, vn2 = -4194301L;
volatile int32_t sink;
static uint16_t base;   /* timer reads, the operands' loads and the result's store */
static cpg_neuron_q_t k_ram;
static int32_t v_ram, g_ram;

static void cycles(const char *what, uint16_t n)
{
    put_str("cycles ");
    put_str(what);
    put_char(' ');
    put_dec(n);
    put_char('\n');
}

#define TIME(what, stmt)                            \
    do {                                            \
        uint16_t t0_, t1_;                          \
        t0_ = TCNT1;                                \
        stmt;                                       \
        t1_ = TCNT1;                                \
        cycles(what, (uint16_t)(t1_ - t0_ - base)); \
    } while (0)

static void load_neuron(uint16_t i)
{
    memcpy_P(&k_ram, &neuron_k[i], sizeof k_ram);
    v_ram = (int32_t)pgm_read_dword(&neuron_vgi[i][0]);
    g_ram = (int32_t)pgm_read_dword(&neuron_vgi[i][1]);
}

int main(void)
{
    uint16_t i;
    TCCR1A = 0;
    TCCR1B = (uint8_t)(1u << CS10);   /* clk/1 */
    for (i = 0; i < MUL_N; ++i)
        put_hex('m', (uint32_t)mul(pgm_read_byte(&mul_op[i]), (int32_t)pgm_read_dword(&mul_a[i]),
                                   (int32_t)pgm_read_dword(&mul_b[i])));
    for (i = 0; i < NEURON_N; ++i) {
        load_neuron(i);
        cpg_sat_events = 0;
        cpg_avr_neuron_step(&k_ram, &v_ram, &g_ram, (int32_t)pgm_read_dword(&neuron_vgi[i][2]));
        put_hex('v', (uint32_t)v_ram);
        put_hex('g', (uint32_t)g_ram);
        put_hex('s', cpg_sat_events);
    }
    /* cycles of single calls: the same statement with an XOR (4 cycles) instead is the baseline */
    {
        uint16_t t0, t1;
        t0 = TCNT1;
        sink = va ^ vb;
        t1 = TCNT1;
        base = (uint16_t)(t1 - t0 - 4u);
    }
    TIME("c_int64_s28", sink = CPG_MULQ_C(va, vb, 28));
    TIME("c_int64_s24", sink = CPG_MULQ_C(va, vb, 24));
    TIME("full_s24", sink = CPG_MULQ(va, vb, 24));
    TIME("full_s30", sink = CPG_MULQ(va, vb, 30));
    TIME("full_s32", sink = CPG_MULQ(va, vb, 32));
    TIME("n1_s24", sink = CPG_MULQ_N1(va, vn1, 24));
    TIME("n1_s32", sink = CPG_MULQ_N1(va, vn1, 32));
    TIME("n2_s24", sink = CPG_MULQ_N2(vn2, vn1, 24));
    base = 0;   /* the neuron step: the call alone (its arguments are registers and addresses) */
    for (i = 0; i < NEURON_N && i < NEURON_TIMED; ++i) {
        int32_t inp = (int32_t)pgm_read_dword(&neuron_vgi[i][2]);
        load_neuron(i);
        TIME(neuron_timed_name[i], cpg_avr_neuron_step(&k_ram, &v_ram, &g_ram, inp));
    }
    put_str("done\n");
    cli();
    sleep_enable();
    sleep_cpu();   /* simavr ends the run: sleeping with interrupts off */
    return 0;
}
