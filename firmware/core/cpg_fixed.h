/* Fixed-point helpers of the CPG core: one multiply macro for every target.
 *
 * CPG_MULQ(a, b, s) = round(a * b / 2^s) for int32 a, b and 1 <= s <= 62, with the
 * product formed exactly in 64 bits. Every multiply of the fixed-point tick goes
 * through it, so a port changes one line: under Microchip XC16 (__XC16__) the 32x32
 * product is assembled from the dsPIC's one-cycle 16x16->32 multiplies
 * (__builtin_mulss / __builtin_muluu / __builtin_mulsu) instead of the compiler's
 * 64-bit library multiply; elsewhere plain int64_t arithmetic is used.
 * Right shifts of negative values are arithmetic on every supported compiler
 * (gcc, avr-gcc, arm-none-eabi-gcc, XC16); the C standard leaves it to them.
 */
#ifndef CPG_FIXED_H
#define CPG_FIXED_H

#include <stdint.h>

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
 * does not, so the AVR keeps the int64 form: docs/firmware.md). Exact: equals the int64 formula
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

#if defined(CPG_USE_MULQ_16X16)
#define CPG_MULQ(a, b, s) cpg_mulq_16x16((a), (b), (s))
#else
/* round(a*b / 2^s): add half an LSB, shift (arithmetic), keep 32 bits. */
#define CPG_MULQ(a, b, s) ((int32_t)((CPG_MUL64((a), (b)) + ((int64_t)1 << ((s) - 1))) >> (s)))
#endif

#endif /* CPG_FIXED_H */
