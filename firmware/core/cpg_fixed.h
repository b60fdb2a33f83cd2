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

/* round(a*b / 2^s): add half an LSB, shift (arithmetic), keep 32 bits. */
#define CPG_MULQ(a, b, s) ((int32_t)((CPG_MUL64((a), (b)) + ((int64_t)1 << ((s) - 1))) >> (s)))

#endif /* CPG_FIXED_H */
