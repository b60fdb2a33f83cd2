/* Fixed-point helpers of the CPG core: one multiply macro for every target.
 *
 * CPG_MULQ(a, b, s) = round(a * b / 2^s) for int32 a, b and 1 <= s <= 62, with the
 * product formed exactly in 64 bits (round half up, the low 32 bits kept). Every multiply
 * of the fixed-point tick goes through it, so a port changes one line: under Microchip
 * XC16 (__XC16__) the 32x32 product is assembled from the dsPIC's one-cycle 16x16->32
 * multiplies (__builtin_mulss / __builtin_muluu / __builtin_mulsu) instead of the
 * compiler's 64-bit library multiply; on the AVR (__AVR__) the shifts 24, 30 and 32 call
 * the multiply-round-shift in assembly (cpg_fixed_avr.S: the same integer for every
 * operand, from the 8x8 hardware multiplier); elsewhere plain int64_t arithmetic is used.
 * CPG_MULQ_N1 (the second operand usually fits int24) and CPG_MULQ_N2 (both usually do)
 * are the same function, hints that only the AVR uses: its shorter paths for such operands
 * check the operands themselves, so a wrong hint costs a few cycles, never a wrong result.
 * Right shifts of negative values are arithmetic on every supported compiler
 * (gcc, avr-gcc, arm-none-eabi-gcc, XC16); the C standard leaves it to them.
 */
#ifndef CPG_FIXED_H
#define CPG_FIXED_H

#include <stdint.h>

/* One neuron's constants in the fixed-point build (the generated cpg_neuron_q[]). */
typedef struct {
    int32_t ha;            /* h a, v format */
    int32_t hb;            /* h b, Q24 */
    int32_t w0;            /* P(h b) - 1 as the core computes it, Q24 */
    int32_t d;             /* v format */
    int32_t decay;         /* 1 - g's RK4 decay factor per update, Q32 */
    int32_t ginc;          /* h ginc, G format */
    int32_t vthresh;       /* v format */
    int32_t c;             /* v format */
    int32_t gz_half;       /* 2^(gz_shift - 1) */
    uint32_t reset_steps;  /* IFA2: updates after a spike at which g resets (t_fire > t_reset) */
    uint16_t link_end;     /* links into this neuron: [link_end of the one before, link_end) */
    uint16_t spike_first;  /* its readout terms: [spike_first, spike_first + spike_n) of cpg_q_spike_* */
    uint8_t spike_n;
    uint8_t gz_shift;      /* G format -> Q24: 1 .. 31 */
    uint8_t has_reset;     /* IFA2 (1) or plain IFA (0) */
} cpg_neuron_q_t;

#if defined(__XC16__) || defined(CPG_EMULATE_XC16_MUL)
/* 32x32 -> 64 from four 16x16 -> 32 partial products (two's complement, exact). */
static inline int64_t cpg_mul32x32(int32_t a, int32_t b)
{
    uint16_t al = (uint16_t)((uint32_t)a & 0xFFFFu), bl = (uint16_t)((uint32_t)b & 0xFFFFu);
    int16_t ah = (int16_t)(a >> 16), bh = (int16_t)(b >> 16);
    int64_t hh = (int64_t)(int32_t)__builtin_mulss(ah, bh);
    int64_t hl = (int64_t)(int32_t)__builtin_mulsu(ah, bl);
    int64_t lh = (int64_t)(int32_t)__builtin_mulsu(bh, al);
    int64_t ll = (int64_t)(uint32_t)__builtin_muluu(al, bl);
    return (int64_t)((uint64_t)hh << 32) + (int64_t)((uint64_t)(hl + lh) << 16) + ll;
}
#define CPG_MUL64(a, b) cpg_mul32x32((a), (b))
#else
#define CPG_MUL64(a, b) ((int64_t)(a) * (int64_t)(b))
#endif

/* round(a*b / 2^s) from four 16x16 -> 32 products and 32-bit words only, for compilers that
 * map 16x16 products onto a hardware multiplier (opt in with -DCPG_USE_MULQ_16X16; avr-gcc 5.4
 * does not, hence the AVR's assembly: docs/firmware.md). Exact: equals the int64 formula
 * for every a, b and 1 <= s <= 62 (the result's low 32 bits; tests/dspic_hal_host_test.c). */
#if defined(__GNUC__)
#define CPG_INLINE static inline __attribute__((always_inline))
#else
#define CPG_INLINE static inline
#endif
CPG_INLINE int32_t cpg_mulq_16x16(int32_t a, int32_t b, uint8_t s)
{
    int16_t ah = (int16_t)(a >> 16), bh = (int16_t)(b >> 16);
    uint16_t al = (uint16_t)((uint32_t)a & 0xFFFFu), bl = (uint16_t)((uint32_t)b & 0xFFFFu);
    uint32_t lo = (uint32_t)al * (uint32_t)bl, t;
    int32_t hi = (int32_t)ah * (int32_t)bh;
    int32_t m = (int32_t)ah * (int32_t)bl;
    t = lo + ((uint32_t)m << 16);
    hi += (m >> 16) + (int32_t)(t < lo);
    lo = t;
    m = (int32_t)bh * (int32_t)al;
    t = lo + ((uint32_t)m << 16);
    hi += (m >> 16) + (int32_t)(t < lo);
    lo = t;
    if (s > 32)
        return (hi + ((int32_t)1 << (s - 33))) >> (s - 32);
    t = lo + ((uint32_t)1 << (s - 1));
    hi += (int32_t)(t < lo);
    if (s == 32)
        return hi;
    return (int32_t)(((uint32_t)hi << (32 - s)) | (t >> s));
}

/* round(a*b / 2^s): add half an LSB, shift (arithmetic), keep 32 bits. The definition. */
#define CPG_MULQ_C(a, b, s) ((int32_t)((CPG_MUL64((a), (b)) + ((int64_t)1 << ((s) - 1))) >> (s)))

#if defined(__AVR__) && !defined(CPG_AVR_NO_ASM)
/* cpg_fixed_avr.S with its own register convention (a r25:r22, b r21:r18, result r25:r22;
 * clobbers only r18-r21, r26, r27, r30, r31, r0), so the caller keeps its other registers. */
#define CPG_AVR_NO_ASMALL(name)                                                                 \
    CPG_INLINE int32_t name(int32_t a, int32_t b)                                              \
    {                                                                                           \
        register int32_t ra __asm__("r22") = a;                                                 \
        register int32_t rb __asm__("r18") = b;                                                 \
        __asm__("%~call " #name : "+r"(ra), "+r"(rb) : : "r0", "r26", "r27", "r30", "r31", "cc"); \
        return ra;                                                                              \
    }
CPG_AVR_NO_ASMALL(cpg_avr_mulq24)
CPG_AVR_NO_ASMALL(cpg_avr_mulq24_n1)
CPG_AVR_NO_ASMALL(cpg_avr_mulq24_n2)
CPG_AVR_NO_ASMALL(cpg_avr_mulq30)
CPG_AVR_NO_ASMALL(cpg_avr_mulq30_n1)
CPG_AVR_NO_ASMALL(cpg_avr_mulq30_n2)
CPG_AVR_NO_ASMALL(cpg_avr_mulq32)
CPG_AVR_NO_ASMALL(cpg_avr_mulq32_n1)
CPG_AVR_NO_ASMALL(cpg_avr_mulq32_n2)
/* s is a constant at every call site: the choice folds away; other shifts take the C definition */
#define CPG_AVR_MULQ(a, b, s, v)                                                          \
    ((s) == 24 ? cpg_avr_mulq24##v((a), (b)) : (s) == 30 ? cpg_avr_mulq30##v((a), (b))   \
     : (s) == 32 ? cpg_avr_mulq32##v((a), (b)) : CPG_MULQ_C((a), (b), (s)))
#define CPG_MULQ(a, b, s) CPG_AVR_MULQ(a, b, s, )
#define CPG_MULQ_N1(a, b, s) CPG_AVR_MULQ(a, b, s, _n1)
#define CPG_MULQ_N2(a, b, s) CPG_AVR_MULQ(a, b, s, _n2)
#elif defined(CPG_USE_MULQ_16X16)
#define CPG_MULQ(a, b, s) cpg_mulq_16x16((a), (b), (s))
#else
#define CPG_MULQ(a, b, s) CPG_MULQ_C(a, b, s)
#endif
#ifndef CPG_MULQ_N1
#define CPG_MULQ_N1(a, b, s) CPG_MULQ(a, b, s)
#define CPG_MULQ_N2(a, b, s) CPG_MULQ(a, b, s)
#endif

/* Saturation (issue 27): the neuron state v, the adaptation G and the filter state are int32 in
 * their own Q formats, chosen from a range run with headroom. Wherever an add or a product of
 * their update could leave int32 for a state the range run never saw, the fixed build saturates
 * at the int32 ends (the format's ends) instead of wrapping, and counts it in cpg_sat_events
 * (cpg_tick moves the count into the state's `saturations`). The operations that provably stay
 * inside int32 (the decay of G and the filter's x - alpha x and y + alpha2 (x - y): contractions;
 * h a + the summed weights: bounded by the exporter) are plain. The AVR assembly saturates the same
 * adds on its fast path (where no product can leave int32) and calls cpg_neuron_step_e for the rest.
 * The Python model of these operations is cpg.firmware.fixed.neuron_step. */
extern uint16_t cpg_sat_events;
extern const int32_t cpg_q_w_table[];

static inline int32_t cpg_sat32(int64_t x)
{
    if (x > INT32_MAX) {
        ++cpg_sat_events;
        return INT32_MAX;
    }
    if (x < INT32_MIN) {
        ++cpg_sat_events;
        return INT32_MIN;
    }
    return (int32_t)x;
}
#if defined(__GNUC__) && __GNUC__ >= 5
/* a + b and a - b saturated: the overflow flag instead of 64-bit sums (2 instructions on the
 * Cortex-M3, none of avr-gcc's 64-bit helpers) */
static inline int32_t cpg_sat_add(int32_t a, int32_t b)
{
    int32_t r;
    if (__builtin_add_overflow(a, b, &r)) {
        ++cpg_sat_events;
        return b > 0 ? INT32_MAX : INT32_MIN;
    }
    return r;
}
static inline int32_t cpg_sat_sub(int32_t a, int32_t b)
{
    int32_t r;
    if (__builtin_sub_overflow(a, b, &r)) {
        ++cpg_sat_events;
        return b < 0 ? INT32_MAX : INT32_MIN;
    }
    return r;
}
#define CPG_SAT_ADD(a, b) cpg_sat_add((a), (b))
#define CPG_SAT_SUB(a, b) cpg_sat_sub((a), (b))
#else
#define CPG_SAT_ADD(a, b) cpg_sat32((int64_t)(a) + (int64_t)(b))
#define CPG_SAT_SUB(a, b) cpg_sat32((int64_t)(a) - (int64_t)(b))
#endif
/* round(a b / 2^s) saturated at the int32 ends (CPG_MULQ keeps the low 32 bits) */
#define CPG_MULQ_SAT(a, b, s) cpg_sat32((CPG_MUL64((a), (b)) + ((int64_t)1 << ((s) - 1))) >> (s))
/* the same for s = 24: a b of |b| < 2^24 (below 1 in Q24) cannot leave int32, so such a b (the common
 * case: z < 1, W(z), the filter's gain without B) takes the plain CPG_MULQ_N1; the value is the same */
#define CPG_MULQ24_SAT(a, b) \
    ((uint32_t)(b) + 0xFFFFFFu < 0x1FFFFFFu ? CPG_MULQ_N1((a), (b), 24) : CPG_MULQ_SAT((a), (b), 24))

#define CPG_FZ 24                           /* z, the G of the products, W = P(z) - 1: Q24 */
#define CPG_W_SHIFT 15                      /* W(z) table step: 2^15 in Q24; 257 entries cover 0 <= z < 1/2 */

/* W = P(z) - 1 for z in Q24: for 0 <= z < 1/2 by linear interpolation in cpg_q_w_table (the
 * polynomial's values at z = i/512: at most 1.6e-7, 2.7 LSB, above it), else in Horner form
 * (saturating: only a z far beyond the exporter's limit of 4 can make its terms leave int32). */
static inline int32_t cpg_rk4_w(int32_t z)
{
    if ((uint32_t)z < ((uint32_t)1 << (CPG_FZ - 1))) {
        uint16_t i = (uint16_t)((uint32_t)z >> CPG_W_SHIFT);
        int32_t t = cpg_q_w_table[i], d = cpg_q_w_table[i + 1] - t, f = z & (((int32_t)1 << CPG_W_SHIFT) - 1);
        return t + ((d * f + ((int32_t)1 << (CPG_W_SHIFT - 1))) >> CPG_W_SHIFT);   /* |d f| < 2^29 */
    }
    return CPG_MULQ_SAT(z, CPG_SAT_SUB(CPG_MULQ_SAT(z, (int32_t)2796203 - CPG_MULQ_SAT((int32_t)699051, z, CPG_FZ), CPG_FZ),
                                       (int32_t)1 << (CPG_FZ - 1)), CPG_FZ);   /* 2796203 = 2^24/6, 699051 = 2^24/24 */
}

/* One neuron's RK4 step before the threshold: *pv = v' and *pg = G' from v, G and e0 = h a + the
 * summed input (v format, already saturated). */
static inline void cpg_neuron_step_sat(const cpg_neuron_q_t *k, int32_t *pv, int32_t *pg, int32_t e)
{
    int32_t v = *pv, g = *pg, w;
    if (g == 0) {
        /* no adaptation (IFA2 after t_reset, or never fired): z = h b, W(z) precomputed with
         * exactly cpg_rk4_w's operations, g d = 0 and g stays 0 */
        e = CPG_SAT_SUB(e, CPG_MULQ24_SAT(v, k->hb));
        w = k->w0;
    } else {
        /* G in Q24 for this update's products (G itself keeps its finer format); |gz| <= 2^30 and
         * |h b| <= 2^26 (the exporter's z limit), so z fits */
        int32_t gz = CPG_SAT_ADD(g, k->gz_half) >> k->gz_shift, z = k->hb + gz;
        w = cpg_rk4_w(z);
        e = CPG_SAT_ADD(e, CPG_MULQ24_SAT(k->d, gz));
        e = CPG_SAT_SUB(e, CPG_MULQ24_SAT(v, z));
        *pg = g - CPG_MULQ_N1(g, k->decay, 32);   /* 0 <= decay < 1/2 (exporter): |G'| <= |G| */
    }
    *pv = CPG_SAT_ADD(v, CPG_SAT_ADD(e, CPG_MULQ24_SAT(e, w)));   /* v + e P(z) */
}
#if defined(__AVR__)
/* the AVR assembly's path for what its fast path does not take (cpg_core.c defines it) */
void cpg_neuron_step_e(const cpg_neuron_q_t *k, int32_t *pv, int32_t *pg, int32_t e);
#endif

#endif /* CPG_FIXED_H */
