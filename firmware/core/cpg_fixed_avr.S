/* The fixed-point core's AVR assembly: CPG_MULQ and one neuron's RK4 step.
 *
 * 1. CPG_MULQ on the AVR: round(a * b / 2^s) for int32 a, b, exactly the portable C definition
 *
 *     (int32_t)(((int64_t)a * b + ((int64_t)1 << (s - 1))) >> s)
 *
 * (round half up, arithmetic shift, low 32 bits kept) for every a and b, in assembly built
 * on the 8x8 hardware multiplier (avr-gcc 5.4 makes a 64-bit library call plus a 64-bit
 * shift of it, ~340 cycles; this is ~70-110). Instantiated for the core's shifts s = 24, 30,
 * 32 (cpg_fixed.h maps CPG_MULQ onto them under __AVR__; any 24 <= s <= 32 assembles).
 *
 * Three entries per shift, exact for every operand:
 *   cpg_avr_mulq<s>     all 16 byte products
 *   cpg_avr_mulq<s>_n1  checks whether b fits int24 (its top byte is the sign of byte 2):
 *                       then 12 byte products, else the full path
 *   cpg_avr_mulq<s>_n2  the same and then a: both fit int24 -> 9 byte products
 *
 * Method: product scanning. The 64-bit product is summed byte column by column (column k
 * holds the byte products a_i b_j with i + j = k) in a three-byte window (column k, k+1,
 * k+2); when column k is complete its byte is final and the window moves up one byte. The
 * top bytes of a and b are signed (MULSU / MULS), so from the first signed product on the
 * window is a signed 24-bit number: a signed product adds its sign to the window's top byte
 * (the multiply leaves the sign in C: `sbc top, zero`) and a new top byte is the sign
 * extension of the old one. The window's magnitude stays below 2^19 (at most four byte
 * products of < 2^16 per column plus the carries), so the sign bit is always right. Column
 * 0's own byte cannot carry and is dropped; the rounding constant 2^(s-1) is put into its
 * column before the sums; the result is bytes 3..6 (s = 24) or bytes 3..7 shifted left by
 * 32 - s bits and taken from byte 4 (s > 24). Columns 7 and up are not needed for s = 24.
 *
 * Calling convention (cpg_fixed.h): a in r25:r22, b in r21:r18, result in r25:r22; clobbers
 * r18-r21, r26, r27, r30, r31, r0 and the flags; r1 is zero again on return. No memory.
 *
 * 2. cpg_avr_neuron_step(k, pv, pg, inp): cpg_neuron_step_sat() of cpg_fixed.h (the saturating
 * RK4 step of one neuron before its threshold), the same integer operations with the multiplies
 * inline and the intermediate values in registers (avr-gcc's code for the C spends more time
 * moving 32-bit values than multiplying). The fast path needs 0 <= gz, z < 2^23 (z < 1/2; with
 * G = 0: 0 <= h b < 2^23 and W(h b) in int24), where no product can leave int32, and saturates
 * its adds through the V flag (SATFIX, counted in cpg_sat_events); anything else calls the C
 * step cpg_neuron_step_e (cpg_core.c), so the result is the C's for every operand.
 * cpg_avr_network_update(...): the fixed-point network_update() of cpg_core.c, the loop over
 * the neurons (inputs, this step, threshold, spike, IFA2 reset) with the registers saved once
 * per update instead of once per neuron. avr-gcc's calling convention.
 *
 * Both are tested against Python integers under simavr (tests/test_firmware_avr.py).
 */

#ifdef __AVR_HAVE_JMP_CALL__
#define XCALL call
#else
#define XCALL rcall
#endif

/* a: r22 (a0) .. r25 (a3); b: r18 (b0) .. r21 (b3); zero: r31 */

.macro COLUMN_INIT s
    mul     r22, r18          ; a0 b0: only its high byte reaches column 1
    mov     r26, r1
  .if ((\s - 1) / 8) == 2
    ldi     r27, (1 << ((\s - 1) % 8))
    ldi     r30, 0
  .else
    ldi     r27, 0
    ldi     r30, (1 << ((\s - 1) % 8))
  .endif
.endm

/* add the unsigned product in r1:r0 to the window lo, mid, top */
.macro ACC lo, mid, top
    add     \lo, r0
    adc     \mid, r1
    adc     \top, r31
.endm

/* the same for a signed product (sign in C from MULSU/MULS) */
.macro ACCS lo, mid, top
    sbc     \top, r31
    add     \lo, r0
    adc     \mid, r1
    adc     \top, r31
.endm

/* new top byte = sign extension of the old top */
.macro SIGNEXT new, old
    clr     \new
    sbrc    \old, 7
    com     \new
.endm

/* jump to `wide` unless top3 is the sign extension of top2 (the operand fits int24) */
.macro NARROW_CHECK top2, top3, wide
    mov     r26, \top2
    lsl     r26
    sbc     r26, r26
    cpse    r26, \top3
    rjmp    \wide
.endm

/* 4 x 4 bytes -> bytes 3..7 in r30 r26 r27 r24 r25 */
.macro FULL_BODY s
    COLUMN_INIT \s
    mul     r22, r19          ; column 1: window r26 r27 r30
    ACC     r26, r27, r30
    mul     r23, r18
    ACC     r26, r27, r30
    clr     r26
    mul     r22, r20          ; column 2: window r27 r30 r26
    ACC     r27, r30, r26
    mul     r23, r19
    ACC     r27, r30, r26
    mul     r24, r18
    ACC     r27, r30, r26
    clr     r27
    mulsu   r21, r22          ; column 3: window r30 r26 r27, signed from here on
    ACCS    r30, r26, r27
    mul     r23, r20
    ACC     r30, r26, r27
    mul     r24, r19
    ACC     r30, r26, r27
    mov     r22, r25          ; a3 -> r22 (a0 is done; MULSU takes r16..r23)
    mulsu   r22, r18
    ACCS    r30, r26, r27
    mov     r18, r24          ; a2 -> r18 (b0 is done)
    SIGNEXT r24, r27
    mulsu   r21, r23          ; column 4: window r26 r27 r24
    ACCS    r26, r27, r24
    mul     r18, r20
    ACC     r26, r27, r24
    mulsu   r22, r19
    ACCS    r26, r27, r24
  .if \s > 24
    SIGNEXT r25, r24
    mulsu   r21, r18          ; column 5: window r27 r24 r25
    ACCS    r27, r24, r25
    mulsu   r22, r20
    ACCS    r27, r24, r25
    muls    r22, r21          ; column 6
    add     r24, r0
    adc     r25, r1
  .else
    mulsu   r21, r18          ; column 5, without column 7
    add     r27, r0
    adc     r24, r1
    mulsu   r22, r20
    add     r27, r0
    adc     r24, r1
    muls    r22, r21          ; column 6: its low byte only
    add     r24, r0
  .endif
.endm

/* 4 x 3 bytes (b2 signed, b3 its sign) -> bytes 3..7 in r30 r26 r27 r24 r25 */
.macro B3_BODY s
    mov     r21, r25          ; a3 -> r21 (b3 is not used)
    COLUMN_INIT \s
    mul     r22, r19          ; column 1: window r26 r27 r30
    ACC     r26, r27, r30
    mul     r23, r18
    ACC     r26, r27, r30
    clr     r26
    mulsu   r20, r22          ; column 2: window r27 r30 r26, signed from here on
    ACCS    r27, r30, r26
    mul     r23, r19
    ACC     r27, r30, r26
    mul     r24, r18
    ACC     r27, r30, r26
    SIGNEXT r27, r26
    mulsu   r20, r23          ; column 3: window r30 r26 r27
    ACCS    r30, r26, r27
    mul     r24, r19
    ACC     r30, r26, r27
    mulsu   r21, r18
    ACCS    r30, r26, r27
    mov     r18, r24          ; a2 -> r18 (b0 is done)
    SIGNEXT r24, r27
    mulsu   r20, r18          ; column 4: window r26 r27 r24
    ACCS    r26, r27, r24
    mulsu   r21, r19
    ACCS    r26, r27, r24
  .if \s > 24
    SIGNEXT r25, r24
    muls    r21, r20          ; column 5: window r27 r24 r25
    ACCS    r27, r24, r25
  .else
    muls    r21, r20          ; column 5, without column 7
    add     r27, r0
    adc     r24, r1
  .endif
.endm

/* 3 x 3 bytes (a2, b2 signed) -> bytes 3..7 in r30 r26 r27 r24 r25 */
.macro AB3_BODY s
    mov     r21, r24          ; a2 -> r21
    COLUMN_INIT \s
    mul     r22, r19          ; column 1: window r26 r27 r30
    ACC     r26, r27, r30
    mul     r23, r18
    ACC     r26, r27, r30
    clr     r26
    mulsu   r20, r22          ; column 2: window r27 r30 r26, signed from here on
    ACCS    r27, r30, r26
    mul     r23, r19
    ACC     r27, r30, r26
    mulsu   r21, r18
    ACCS    r27, r30, r26
    SIGNEXT r27, r26
    mulsu   r20, r23          ; column 3: window r30 r26 r27
    ACCS    r30, r26, r27
    mulsu   r21, r19
    ACCS    r30, r26, r27
    SIGNEXT r24, r27
    muls    r21, r20          ; column 4: window r26 r27 r24
    ACCS    r26, r27, r24
  .if \s > 24
    SIGNEXT r25, r24
  .endif
.endm

/* bytes 3..7 (r30 r26 r27 r24 r25) -> the result in r25:r22 */
.macro EXTRACT s
  .if \s == 24
    mov     r25, r24
    mov     r24, r27
    mov     r23, r26
    mov     r22, r30
  .else
    .rept (32 - \s)
    lsl     r30
    rol     r26
    rol     r27
    rol     r24
    rol     r25
    .endr
    movw    r22, r26
  .endif
    clr     r1
    ret
.endm

.macro MULQ_FUNCTIONS s
  .if (\s < 24) || (\s > 32)
    .error "cpg_fixed_avr.S: shifts 24..32 only"
  .endif
    .section .text.cpg_avr_mulq\s, "ax", @progbits
    .global cpg_avr_mulq\s\()_n2
    .type   cpg_avr_mulq\s\()_n2, @function
cpg_avr_mulq\s\()_n2:
    clr     r31
    NARROW_CHECK r20, r21, .Lfull\s
    NARROW_CHECK r24, r25, .Lb3\s
    AB3_BODY \s
    rjmp    .Lextract\s
    .size   cpg_avr_mulq\s\()_n2, . - cpg_avr_mulq\s\()_n2

    .global cpg_avr_mulq\s\()_n1
    .type   cpg_avr_mulq\s\()_n1, @function
cpg_avr_mulq\s\()_n1:
    clr     r31
    NARROW_CHECK r20, r21, .Lfull\s
.Lb3\s:
    B3_BODY \s
    rjmp    .Lextract\s
    .size   cpg_avr_mulq\s\()_n1, . - cpg_avr_mulq\s\()_n1

    .global cpg_avr_mulq\s
    .type   cpg_avr_mulq\s, @function
cpg_avr_mulq\s:
    clr     r31
.Lfull\s:
    FULL_BODY \s
.Lextract\s:
    EXTRACT \s
    .size   cpg_avr_mulq\s, . - cpg_avr_mulq\s
.endm

    MULQ_FUNCTIONS 24
    MULQ_FUNCTIONS 30
    MULQ_FUNCTIONS 32

/* ---------------------------------------------------------------------------------------------
 * 2. cpg_avr_neuron_step
 *
 * void cpg_avr_neuron_step(const cpg_neuron_q_t *k, int32_t *pv, int32_t *pg, int32_t inp)
 *   k r25:r24, pv r23:r22, pg r21:r20, inp r19:r16 (avr-gcc ABI).
 * Registers: Y = k, r15:r14 = pv, r17:r16 = pg, r5:r2 = e, r9:r6 = G in Q24 (gz).
 * cpg_neuron_q_t offsets (checked against offsetof in cpg_core.c):
 */
#define K_HA      0
#define K_HB      4
#define K_W0      8
#define K_D       12
#define K_DECAY   16
#define K_GINC    20
#define K_VTHRESH 24
#define K_C       28
#define K_GZHALF  32
#define K_RESET   36
#define K_LINKEND 40
#define K_SPIKEFIRST 42
#define K_SPIKEN  44
#define K_GZSHIFT 45
#define K_HASRESET 46
#define K_SIZE    47

.macro LDK4 b0, b1, b2, b3, off
    ldd     \b0, Y + \off
    ldd     \b1, Y + \off + 1
    ldd     \b2, Y + \off + 2
    ldd     \b3, Y + \off + 3
.endm

/* b (r21:r18) usually fits int24: the inline 4 x 3 path, else the exact full entry. Result of
 * shift 24 in r24 r27 r26 r30 (msb .. lsb), of shift 32 in r25 r24 r27 r26. */
.macro MULQ_B24 s
    clr     r31
    NARROW_CHECK r20, r21, .Lwide\@
    B3_BODY \s
    rjmp    .Lend\@
.Lwide\@:
    XCALL   cpg_avr_mulq\s
  .if \s == 24
    mov     r30, r22
    mov     r26, r23
    mov     r27, r24
    mov     r24, r25
  .else
    movw    r26, r22
  .endif
.Lend\@:
.endm

/* z = h b + gz -> r21:r18 */
.macro Z_FROM_GZ
    LDK4    r18, r19, r20, r21, K_HB
    add     r18, r6
    adc     r19, r7
    adc     r20, r8
    adc     r21, r9
.endm


/* W = P(z) - 1 for 0 <= z < 2^23 (r21 = 0) from cpg_q_w_table, exactly rk4_w():
 * t + ((d f + 2^14) >> 15), i = z >> 15, f = z & 0x7fff, t = T[i], d = T[i + 1] - t (|d| < 2^15).
 * Result in r21:r18. */
.macro W_FROM_TABLE
    mov     r26, r20
    mov     r0, r19
    lsl     r0
    rol     r26               ; i = z >> 15
    clr     r27
    lsl     r26
    rol     r27
    lsl     r26
    rol     r27               ; 4 i
    subi    r26, lo8(-(cpg_q_w_table))
    sbci    r27, hi8(-(cpg_q_w_table))
    ld      r22, X+           ; t
    ld      r23, X+
    ld      r24, X+
    ld      r25, X+
    ld      r30, X+           ; the low half of T[i + 1]
    ld      r31, X
    sub     r30, r22          ; d = T[i + 1] - t
    sbc     r31, r23
    mov     r21, r31          ; d: r21:r30 (MULSU takes r16..r23); r31 = 0 is the zero
    clr     r31
    andi    r19, 0x7f         ; f = r19:r18
    ldi     r26, 0x40         ; bytes 1..3 of d f + 2^14 in r20 r27 r26
    clr     r27
    clr     r20
    mul     r30, r18
    add     r26, r1
    adc     r27, r31
    mul     r30, r19
    add     r26, r0
    adc     r27, r1
    adc     r20, r31
    mulsu   r21, r18
    sbc     r20, r31
    add     r26, r0
    adc     r27, r1
    adc     r20, r31
    mulsu   r21, r19
    add     r27, r0
    adc     r20, r1
    lsl     r26               ; >> 15: r20:r27, |.| < 2^14
    rol     r27
    rol     r20
    clr     r19
    sbrc    r20, 7
    com     r19
    add     r22, r27
    adc     r23, r20
    adc     r24, r19
    adc     r25, r19
    movw    r18, r22
    movw    r20, r24
.endm

/* After a 4-byte add or subtract whose V flag says it left int32: the result saturated at the
 * int32 end of the true sign (the wrapped result's sign inverted), counted in cpg_sat_events
 * (cpg_fixed.h's CPG_SAT_ADD / CPG_SAT_SUB). 2 cycles when it did not overflow. */
.macro SATFIX b0, b1, b2, b3
    brvc    .Lsatok\@
    lsl     \b3               ; C = the wrapped sign; the true one is the other
    sbc     \b0, \b0
    mov     \b1, \b0
    mov     \b2, \b0
    mov     \b3, \b0
    com     \b3
    bst     \b3, 7
    mov     \b3, \b0
    bld     \b3, 7            ; 0x7fffffff (wrapped negative) or 0x80000000
    push    r24
    push    r25
    lds     r24, cpg_sat_events
    lds     r25, cpg_sat_events + 1
    adiw    r24, 1
    sts     cpg_sat_events, r24
    sts     cpg_sat_events + 1, r25
    pop     r25
    pop     r24
.Lsatok\@:
.endm

/* jump to `target` unless the 4-byte value with bytes 2, 3 = b2, b3 lies in 0 .. 2^23 - 1 */
.macro UNLESS_U23 b2, b3, target
    tst     \b3
    brne    .Lfar\@
    sbrs    \b2, 7
    rjmp    .Lnear\@
.Lfar\@:
    rjmp    \target
.Lnear\@:
.endm

/* One neuron's RK4 step (cpg_neuron_step_sat of cpg_fixed.h): Y = k, r15:r14 = pv, r17:r16 = pg and
 * e = h a + inp in r5:r2 on entry; stores v' (also left in r21:r18) and G'; r1 = 0 on exit. */
.macro NEURON_BODY
    movw    r30, r16
    ld      r22, Z            ; G
    ldd     r23, Z + 1
    ldd     r24, Z + 2
    ldd     r25, Z + 3
    mov     r0, r22
    or      r0, r23
    or      r0, r24
    or      r0, r25
    brne    .Lgz\@
    rjmp    .Lg0\@
.Lgz\@:                         ; gz = (G + gz_half) >> gz_shift
    LDK4    r6, r7, r8, r9, K_GZHALF
    add     r6, r22
    adc     r7, r23
    adc     r8, r24
    adc     r9, r25
    SATFIX  r6, r7, r8, r9
    ldd     r26, Y + K_GZSHIFT
.Lgz_bytes\@:
    cpi     r26, 8
    brlo    .Lgz_bits\@
    mov     r6, r7
    mov     r7, r8
    mov     r8, r9
    lsl     r9
    sbc     r9, r9
    subi    r26, 8
    rjmp    .Lgz_bytes\@
.Lgz_bits\@:
    subi    r26, 1
    brcs    .Lgz_done\@
    asr     r9
    ror     r8
    ror     r7
    ror     r6
    rjmp    .Lgz_bits\@
.Lgz_done\@:                    ; the fast path needs 0 <= gz, z < 2^23: no product can leave int32
    UNLESS_U23 r8, r9, .Lslow\@
    Z_FROM_GZ
    UNLESS_U23 r20, r21, .Lslow\@
    LDK4    r18, r19, r20, r21, K_DECAY   ; G' = G - MULQ(G, decay, 32)
    MULQ_B24 32
    movw    r30, r16
    ld      r18, Z
    ldd     r19, Z + 1
    ldd     r20, Z + 2
    ldd     r21, Z + 3
    sub     r18, r26
    sbc     r19, r27
    sbc     r20, r24
    sbc     r21, r25
    st      Z, r18
    std     Z + 1, r19
    std     Z + 2, r20
    std     Z + 3, r21
    LDK4    r22, r23, r24, r25, K_D   ; e += MULQ(d, gz, 24)
    movw    r18, r6
    movw    r20, r8
    MULQ_B24 24
    add     r2, r30
    adc     r3, r26
    adc     r4, r27
    adc     r5, r24
    SATFIX  r2, r3, r4, r5
    Z_FROM_GZ
    movw    r30, r14          ; e -= MULQ(v, z, 24)
    ld      r22, Z
    ldd     r23, Z + 1
    ldd     r24, Z + 2
    ldd     r25, Z + 3
    clr     r31
    B3_BODY 24
    sub     r2, r30
    sbc     r3, r26
    sbc     r4, r27
    sbc     r5, r24
    SATFIX  r2, r3, r4, r5
    Z_FROM_GZ
    W_FROM_TABLE              ; W in (-2^22, 0]: fits int24
    movw    r22, r2
    movw    r24, r4
    clr     r31
    B3_BODY 24
    rjmp    .Lvn\@

.Lg0\@:                         ; G = 0: e -= MULQ(v, h b, 24), W = W(h b), G stays 0
    LDK4    r18, r19, r20, r21, K_HB   ; the fast path needs 0 <= h b < 2^23 and W(h b) in int24
    UNLESS_U23 r20, r21, .Lslow\@
    ldd     r26, Y + K_W0 + 2
    ldd     r27, Y + K_W0 + 3
    NARROW_CHECK r26, r27, .Lslow\@
    movw    r30, r14
    ld      r22, Z
    ldd     r23, Z + 1
    ldd     r24, Z + 2
    ldd     r25, Z + 3
    MULQ_B24 24
    sub     r2, r30
    sbc     r3, r26
    sbc     r4, r27
    sbc     r5, r24
    SATFIX  r2, r3, r4, r5
    LDK4    r18, r19, r20, r21, K_W0
    movw    r22, r2
    movw    r24, r4
    MULQ_B24 24
.Lvn\@:                         ; v' = v + (e + MULQ(e, W, 24)), the product in r24 r27 r26 r30
    add     r2, r30
    adc     r3, r26
    adc     r4, r27
    adc     r5, r24
    SATFIX  r2, r3, r4, r5
    movw    r30, r14
    ld      r18, Z
    ldd     r19, Z + 1
    ldd     r20, Z + 2
    ldd     r21, Z + 3
    add     r18, r2
    adc     r19, r3
    adc     r20, r4
    adc     r21, r5
    SATFIX  r18, r19, r20, r21
    st      Z, r18
    std     Z + 1, r19
    std     Z + 2, r20
    std     Z + 3, r21
    rjmp    .Lbody_end\@
.Lslow\@:                       ; anything else: the C step (cpg_core.c), from the saturated e0 = h a + inp
    clr     r1
    push    r16
    push    r17
    movw    r20, r16          ; pg
    movw    r22, r14          ; pv
    movw    r24, r28          ; k
    movw    r16, r2           ; e0
    movw    r18, r4
    XCALL   cpg_neuron_step_e
    pop     r17
    pop     r16
    movw    r30, r14          ; v' -> r21:r18
    ld      r18, Z
    ldd     r19, Z + 1
    ldd     r20, Z + 2
    ldd     r21, Z + 3
.Lbody_end\@:
    clr     r1
.endm

    .section .text.cpg_avr_neuron_step, "ax", @progbits
    .global cpg_avr_neuron_step
    .type   cpg_avr_neuron_step, @function
cpg_avr_neuron_step:
    push    r2
    push    r3
    push    r4
    push    r5
    push    r6
    push    r7
    push    r8
    push    r9
    push    r14
    push    r15
    push    r16
    push    r17
    push    r28
    push    r29
    movw    r28, r24          ; Y = k
    movw    r14, r22          ; pv
    LDK4    r2, r3, r4, r5, K_HA
    add     r2, r16           ; e = h a + inp
    adc     r3, r17
    adc     r4, r18
    adc     r5, r19
    SATFIX  r2, r3, r4, r5
    movw    r16, r20          ; pg
    NEURON_BODY
    pop     r29
    pop     r28
    pop     r17
    pop     r16
    pop     r15
    pop     r14
    pop     r9
    pop     r8
    pop     r7
    pop     r6
    pop     r5
    pop     r4
    pop     r3
    pop     r2
    ret
    .size   cpg_avr_neuron_step, . - cpg_avr_neuron_step

/* ---------------------------------------------------------------------------------------------
 * cpg_avr_network_update
 *
 * void cpg_avr_network_update(const cpg_neuron_q_t *k, int32_t *v, int32_t *g, uint32_t *fire_steps,
 *                             uint8_t *out, const uint8_t *source_on, uint8_t *row, uint8_t n, int32_t *sig)
 *   k r25:r24, v r23:r22, g r21:r20, fire_steps r19:r18, out r17:r16, source_on r15:r14,
 *   row r13:r12, n r10, sig r9:r8. For each of the n neurons, as network_update() in cpg_core.c:
 *   inp = sum of cpg_link_weight[l] over its links l whose cpg_link_source[l] is on in
 *   source_on (out itself for Gauss-Seidel, a copy of it for Jacobi); the RK4 step; fire_steps
 *   counts up to reset_steps; v' > vthresh: v = c, G += h ginc, fire_steps = 0, out = 1, the
 *   neuron's bit in row and its readout gains added to sig[joint], else out = 0; IFA2:
 *   fire_steps >= reset_steps -> G = 0.
 * Registers as NEURON_BODY plus r13:r12 = the link pointer into cpg_link_source, r11:r10 = into
 * cpg_link_weight; the rest in a static frame (not reentrant: one network update at a time).
 */
    .lcomm  net_frame, 12
#define F_PF   (net_frame + 0)
#define F_PO   (net_frame + 2)
#define F_SRC  (net_frame + 4)
#define F_ROW  (net_frame + 6)
#define F_BIT  (net_frame + 8)
#define F_N    (net_frame + 9)
#define F_SIG  (net_frame + 10)

    .section .text.cpg_avr_network_update, "ax", @progbits
    .global cpg_avr_network_update
    .type   cpg_avr_network_update, @function
cpg_avr_network_update:
    push    r2
    push    r3
    push    r4
    push    r5
    push    r6
    push    r7
    push    r8
    push    r9
    push    r10
    push    r11
    push    r12
    push    r13
    push    r14
    push    r15
    push    r16
    push    r17
    push    r28
    push    r29
    sts     F_PF, r18
    sts     F_PF + 1, r19
    sts     F_PO, r16
    sts     F_PO + 1, r17
    sts     F_SRC, r14
    sts     F_SRC + 1, r15
    sts     F_ROW, r12
    sts     F_ROW + 1, r13
    sts     F_N, r10
    sts     F_SIG, r8
    sts     F_SIG + 1, r9
    ldi     r18, 1
    sts     F_BIT, r18
    movw    r28, r24          ; Y = k
    movw    r14, r22          ; pv
    movw    r16, r20          ; pg
    ldi     r18, lo8(cpg_link_source)
    ldi     r19, hi8(cpg_link_source)
    movw    r12, r18
    ldi     r18, lo8(cpg_link_weight)
    ldi     r19, hi8(cpg_link_weight)
    movw    r10, r18
.Lnet_neuron:
    lds     r26, F_SRC        ; inp = sum over the links into this neuron -> r21:r18
    lds     r27, F_SRC + 1
    ldd     r24, Y + K_LINKEND
    ldd     r25, Y + K_LINKEND + 1
    subi    r24, lo8(-(cpg_link_source))
    sbci    r25, hi8(-(cpg_link_source))
    clr     r18
    clr     r19
    movw    r20, r18
.Lnet_link:
    cp      r12, r24
    cpc     r13, r25
    brsh    .Lnet_links_done
    movw    r30, r12
    ld      r0, Z+            ; the source
    movw    r12, r30
    movw    r30, r26
    add     r30, r0
    adc     r31, r1
    ld      r0, Z             ; on?
    movw    r30, r10
    tst     r0
    breq    .Lnet_link_off
    ld      r22, Z+
    add     r18, r22
    ld      r22, Z+
    adc     r19, r22
    ld      r22, Z+
    adc     r20, r22
    ld      r22, Z+
    adc     r21, r22
    rjmp    .Lnet_link_next
.Lnet_link_off:
    adiw    r30, 4
.Lnet_link_next:
    movw    r10, r30
    rjmp    .Lnet_link
.Lnet_links_done:
    LDK4    r2, r3, r4, r5, K_HA
    add     r2, r18           ; e = h a + inp
    adc     r3, r19
    adc     r4, r20
    adc     r5, r21
    SATFIX  r2, r3, r4, r5
    NEURON_BODY               ; v' in r21:r18
    lds     r30, F_PF         ; fire_steps (+1 below reset_steps) -> r25:r22
    lds     r31, F_PF + 1
    ld      r22, Z
    ldd     r23, Z + 1
    ldd     r24, Z + 2
    ldd     r25, Z + 3
    LDK4    r6, r7, r8, r9, K_RESET
    cp      r22, r6
    cpc     r23, r7
    cpc     r24, r8
    cpc     r25, r9
    brsh    .Lnet_counted
    subi    r22, 0xff
    sbci    r23, 0xff
    sbci    r24, 0xff
    sbci    r25, 0xff
.Lnet_counted:
    LDK4    r2, r3, r4, r5, K_VTHRESH
    lds     r26, F_PO
    lds     r27, F_PO + 1
    cp      r2, r18           ; vthresh < v': a spike
    cpc     r3, r19
    cpc     r4, r20
    cpc     r5, r21
    brlt    .Lnet_spike
    st      X, r1             ; out = 0
    rjmp    .Lnet_reset
.Lnet_spike:
    LDK4    r2, r3, r4, r5, K_C
    movw    r30, r14          ; v = c
    st      Z, r2
    std     Z + 1, r3
    std     Z + 2, r4
    std     Z + 3, r5
    LDK4    r18, r19, r20, r21, K_GINC
    movw    r30, r16          ; G += h ginc
    ld      r2, Z
    ldd     r3, Z + 1
    ldd     r4, Z + 2
    ldd     r5, Z + 3
    add     r2, r18
    adc     r3, r19
    adc     r4, r20
    adc     r5, r21
    SATFIX  r2, r3, r4, r5
    st      Z, r2
    std     Z + 1, r3
    std     Z + 2, r4
    std     Z + 3, r5
    clr     r22               ; fire_steps = 0
    clr     r23
    movw    r24, r22
    ldi     r18, 1            ; out = 1, the bit in row
    st      X, r18
    lds     r30, F_ROW
    lds     r31, F_ROW + 1
    ld      r0, Z
    lds     r18, F_BIT
    or      r0, r18
    st      Z, r0
    ldd     r0, Y + K_SPIKEN  ; sig[joint] += gain for this neuron's readout terms
    tst     r0
    breq    .Lnet_reset
    ldd     r30, Y + K_SPIKEFIRST
    ldd     r31, Y + K_SPIKEFIRST + 1
    movw    r26, r30
    subi    r26, lo8(-(cpg_q_spike_joint))
    sbci    r27, hi8(-(cpg_q_spike_joint))
    lsl     r30
    rol     r31
    lsl     r30
    rol     r31
    subi    r30, lo8(-(cpg_q_spike_gain))
    sbci    r31, hi8(-(cpg_q_spike_gain))
.Lnet_term:
    ld      r18, X+           ; the joint
    ld      r2, Z+            ; the gain
    ld      r3, Z+
    ld      r4, Z+
    ld      r5, Z+
    movw    r20, r30
    lds     r30, F_SIG
    lds     r31, F_SIG + 1
    lsl     r18
    lsl     r18
    add     r30, r18
    adc     r31, r1
    ld      r18, Z
    add     r18, r2
    st      Z, r18
    ldd     r18, Z + 1
    adc     r18, r3
    std     Z + 1, r18
    ldd     r18, Z + 2
    adc     r18, r4
    std     Z + 2, r18
    ldd     r18, Z + 3
    adc     r18, r5
    std     Z + 3, r18
    movw    r30, r20
    dec     r0
    brne    .Lnet_term
.Lnet_reset:
    ldd     r0, Y + K_HASRESET
    tst     r0
    breq    .Lnet_store_fire
    cp      r22, r6           ; IFA2: fire_steps >= reset_steps -> G = 0
    cpc     r23, r7
    cpc     r24, r8
    cpc     r25, r9
    brlo    .Lnet_store_fire
    movw    r30, r16
    st      Z, r1
    std     Z + 1, r1
    std     Z + 2, r1
    std     Z + 3, r1
.Lnet_store_fire:
    lds     r30, F_PF
    lds     r31, F_PF + 1
    st      Z+, r22
    st      Z+, r23
    st      Z+, r24
    st      Z+, r25
    sts     F_PF, r30         ; the next neuron's
    sts     F_PF + 1, r31
    lds     r26, F_PO
    lds     r27, F_PO + 1
    adiw    r26, 1
    sts     F_PO, r26
    sts     F_PO + 1, r27
    lds     r18, F_BIT        ; the next bit of row
    lsl     r18
    brne    .Lnet_bit
    lds     r30, F_ROW
    lds     r31, F_ROW + 1
    adiw    r30, 1
    sts     F_ROW, r30
    sts     F_ROW + 1, r31
    ldi     r18, 1
.Lnet_bit:
    sts     F_BIT, r18
    adiw    r28, K_SIZE       ; the next neuron
    movw    r30, r14
    adiw    r30, 4
    movw    r14, r30
    movw    r30, r16
    adiw    r30, 4
    movw    r16, r30
    lds     r18, F_N
    dec     r18
    sts     F_N, r18
    breq    .Lnet_done
    rjmp    .Lnet_neuron
.Lnet_done:
    pop     r29
    pop     r28
    pop     r17
    pop     r16
    pop     r15
    pop     r14
    pop     r13
    pop     r12
    pop     r11
    pop     r10
    pop     r9
    pop     r8
    pop     r7
    pop     r6
    pop     r5
    pop     r4
    pop     r3
    pop     r2
    ret
    .size   cpg_avr_network_update, . - cpg_avr_network_update
