/* The tick path: network updates, filter, frozen scaling, limits, servo pulses.
 *
 * Float builds repeat the Python kernel's and filter's floating-point operations one
 * for one (cpg/sim/kernel.py, cpg/readout/filter.py): same expressions, same order,
 * coupling inputs summed from 0 in ascending source order. The fixed-point build uses
 * the exact RK4 solution of the split integrator's linear v equation (docs/firmware.md):
 *   z = h (b + g),  P(z) = 1 - z/2 + z^2/6 - z^3/24,  v' = v + (h (a + I + g d) - z v) P(z)
 * (G = h g in the neuron's own G format) and g' = g - g (1 - gamma) with gamma = RK4's decay
 * factor for h/tau (a constant per neuron).
 * No libc beyond <stdint.h>/<stddef.h>; no floating point in the fixed build.
 */
#include "cpg_core.h"
#include "cpg_fixed.h"

#if defined(CPG_FORMAT_FIXED)

#define FZ 24                      /* z, the G of the products, W = P(z) - 1, P's Horner terms: Q24 */
#define FD 32                      /* 1 - (g's decay factor): Q32 */
#define FA 30                      /* filter alpha: Q30 */
#define FG1 24                     /* filter gain1 = alpha1 (1 + B lasttime): Q24 */
#define ONE_24 ((uint64_t)1 << 24)
#endif

#if !defined(CPG_FORMAT_FIXED) && CPG_INTEGRATOR_JOINT
#define CPG_JOINT_RK4 1
#else
#define CPG_JOINT_RK4 0
#endif

#if defined(CPG_FORMAT_FIXED) && CPG_INTEGRATOR_JOINT
#error "the fixed-point core implements the split integrator only (the exporter refuses joint)"
#endif

#if defined(CPG_FORMAT_FIXED)
/* alpha1 = K / (1 + K + A h n) and alpha1 (1 + B h n) for a spike interval of n updates. */
static void filter_gains(cpg_state_t *s, uint8_t j)
{
    uint32_t n = s->lasttime_steps[j];
    uint64_t den = ONE_24 + (uint64_t)cpg_q_k1[j] + (uint64_t)cpg_q_ah[j] * n;       /* Q24 */
    uint64_t alpha = (((uint64_t)cpg_q_k1[j] << FA) + den / 2u) / den;               /* Q30 */
    uint64_t boost = ONE_24 + (uint64_t)cpg_q_bh[j] * n;                             /* Q24 */
    s->alpha1[j] = (int32_t)alpha;
    s->gain1[j] = (int32_t)((alpha * boost + ((uint64_t)1 << (FA - 1))) >> FA);      /* Q24 */
}
#endif

void cpg_init(cpg_state_t *s)
{
    uint8_t i, j;
    for (i = 0; i < CPG_N_NEURONS; ++i) {
        s->v[i] = cpg_init_v[i];
        s->g[i] = cpg_init_g[i];
#if defined(CPG_FORMAT_FIXED)
        s->fire_steps[i] = cpg_init_fire_steps[i];
#else
        s->t_fire[i] = cpg_init_t_fire[i];
#endif
        s->out[i] = cpg_init_out[i];
    }
    for (j = 0; j < CPG_N_JOINTS; ++j) {
        s->fx[j] = cpg_init_fx[j];
        s->fy[j] = cpg_init_fy[j];
#if defined(CPG_FORMAT_FIXED)
        s->lasttime_steps[j] = cpg_init_lasttime_steps[j];
        s->tspike_steps[j] = cpg_init_tspike_steps[j];
        filter_gains(s, j);
#else
        s->lasttime[j] = cpg_init_lasttime[j];
        s->tspike[j] = cpg_init_tspike[j];
#endif
    }
    s->step = CPG_INIT_STEP;
#if defined(CPG_FORMAT_FIXED)
    s->saturations = 0;
    cpg_sat_events = 0;
#endif
#if CPG_N_INPUTS > 0
    for (i = 0; i < CPG_N_NEURONS; ++i)
        s->i_ext[i] = 0;
    for (j = 0; j < CPG_N_INPUTS; ++j) {
        s->in_previous[j] = 0;
        s->in_heard[j] = 0;
        s->in_pulse_left[j] = 0;
    }
#endif
    s->mode = CPG_MODE_NETWORK;
    s->playback_row = 0;
    s->playback_rows = 0;
    s->playback = NULL;
}

void cpg_state_changed(cpg_state_t *s)
{
#if defined(CPG_FORMAT_FIXED)
    uint8_t j;
    for (j = 0; j < CPG_N_JOINTS; ++j)
        filter_gains(s, j);
#else
    (void)s;
#endif
}

#if CPG_N_INPUTS > 0
void cpg_inputs(cpg_state_t *s, const cpg_level_t *level, const uint8_t *present)
{
    uint16_t t;
    uint8_t k, i;
    for (k = 0; k < CPG_N_INPUTS; ++k) {
        if (!present[k])
            continue;
        if (cpg_in_has_pulse[k] && s->in_heard[k]) {
            const cpg_level_t lvl = level[k], prev = s->in_previous[k], thr = cpg_in_threshold[k];
            if (cpg_in_rising[k] ? (prev < thr && thr <= lvl) : (lvl < thr && thr <= prev))
                s->in_pulse_left[k] = cpg_in_ticks[k];
        }
        s->in_previous[k] = level[k];
        s->in_heard[k] = 1;
    }
    for (i = 0; i < CPG_N_NEURONS; ++i)
        s->i_ext[i] = 0;
#if CPG_N_GAIN_TERMS > 0
    for (t = 0; t < CPG_N_GAIN_TERMS; ++t) {
        k = cpg_in_gain_input[t];
        if (present[k]) {
            i = cpg_in_gain_neuron[t];
#if defined(CPG_FORMAT_FIXED)
            /* h gain level in the neuron's v format: (Q16.16 level) x (h gain << shift - 16) >> shift */
            s->i_ext[i] = CPG_SAT_ADD(s->i_ext[i], CPG_MULQ_SAT(level[k], cpg_in_gain[t], cpg_in_gain_shift[t]));
#else
            s->i_ext[i] = s->i_ext[i] + cpg_in_gain[t] * level[k];
#endif
        }
    }
#endif
#if CPG_N_PULSE_TERMS > 0
    for (t = 0; t < CPG_N_PULSE_TERMS; ++t) {
        k = cpg_in_pulse_input[t];
        if (s->in_pulse_left[k] > 0) {
            i = cpg_in_pulse_neuron[t];
#if defined(CPG_FORMAT_FIXED)
            s->i_ext[i] = CPG_SAT_ADD(s->i_ext[i], cpg_in_amplitude[t]);
#else
            s->i_ext[i] = s->i_ext[i] + cpg_in_amplitude[t];
#endif
        }
    }
#endif
    for (k = 0; k < CPG_N_INPUTS; ++k)
        if (s->in_pulse_left[k] > 0)
            --s->in_pulse_left[k];
}
#endif

int cpg_playback_load(cpg_state_t *s, const int16_t *centideg, uint16_t rows)
{
    if (centideg == NULL || rows == 0)
        return -1;
    s->playback = centideg;
    s->playback_rows = rows;
    s->playback_row = 0;
    return 0;
}

int cpg_set_mode(cpg_state_t *s, uint8_t mode)
{
    if (mode == CPG_MODE_PLAYBACK && s->playback_rows == 0)
        return -1;
    if (mode != CPG_MODE_NETWORK && mode != CPG_MODE_PLAYBACK)
        return -1;
    s->mode = mode;
    return 0;
}

uint16_t cpg_pulse_us(uint8_t joint, int32_t angle_q16)
{
    const int32_t *a = cpg_cal_angle_q16[joint];
    const uint16_t *p = cpg_cal_pulse_us[joint];
    uint8_t k = 0;
    int32_t us;
    if (angle_q16 <= a[0])
        return p[0];
    if (angle_q16 >= a[CPG_CAL_POINTS - 1])
        return p[CPG_CAL_POINTS - 1];
    while (k + 2 < CPG_CAL_POINTS && angle_q16 >= a[k + 1])
        ++k;
    /* slope in Q16 us per degree; (Q16 deg x Q16 us/deg) >> 32 = us */
    us = (int32_t)p[k] + CPG_MULQ_N1(angle_q16 - a[k], cpg_cal_slope_q16[joint][k], 32);
    return (uint16_t)us;
}

#if defined(CPG_FORMAT_FIXED) && defined(__AVR__) && !defined(CPG_AVR_NO_ASM)
#define CPG_AVR_ASM 1
/* The AVR runs the fixed-point network_update() below in assembly, the same integer operations
 * (cpg_fixed_avr.S: cpg_avr_network_update; its neuron step is cpg_avr_neuron_step). The assembly
 * has no input term: a controller with sensor inputs runs the C network update on the AVR. */
#if CPG_N_INPUTS == 0
#define CPG_AVR_NETWORK 1
#endif
void cpg_avr_network_update(const cpg_neuron_q_t *k, int32_t *v, int32_t *g, uint32_t *fire_steps, uint8_t *out,
                            const uint8_t *source_on, uint8_t *row, uint8_t n, int32_t *sig);
/* the assembly's offsets of cpg_neuron_q_t (a negative array size fails the build) */
#define CPG_AVR_OFFSET(field, at) typedef char cpg_avr_offset_##field[offsetof(cpg_neuron_q_t, field) == (at) ? 1 : -1]
CPG_AVR_OFFSET(ha, 0);
CPG_AVR_OFFSET(hb, 4);
CPG_AVR_OFFSET(w0, 8);
CPG_AVR_OFFSET(d, 12);
CPG_AVR_OFFSET(decay, 16);
CPG_AVR_OFFSET(ginc, 20);
CPG_AVR_OFFSET(vthresh, 24);
CPG_AVR_OFFSET(c, 28);
CPG_AVR_OFFSET(gz_half, 32);
CPG_AVR_OFFSET(reset_steps, 36);
CPG_AVR_OFFSET(link_end, 40);
CPG_AVR_OFFSET(spike_first, 42);
CPG_AVR_OFFSET(spike_n, 44);
CPG_AVR_OFFSET(gz_shift, 45);
CPG_AVR_OFFSET(has_reset, 46);
typedef char cpg_avr_size_neuron_q[sizeof(cpg_neuron_q_t) == 47 ? 1 : -1];
#endif
#if defined(CPG_FORMAT_FIXED)
uint16_t cpg_sat_events;

#if defined(CPG_AVR_ASM)
void cpg_neuron_step_e(const cpg_neuron_q_t *k, int32_t *pv, int32_t *pg, int32_t e)
{
    cpg_neuron_step_sat(k, pv, pg, e);
}
#endif
#if !defined(CPG_AVR_NETWORK)
/* One neuron's RK4 step before the threshold (cpg_neuron_step_sat in cpg_fixed.h, saturating); the
 * AVR runs the same integer operations in assembly (cpg_avr_neuron_step in cpg_fixed_avr.S;
 * tests/test_firmware_avr.py). */
static void neuron_step(const cpg_neuron_q_t *k, int32_t *pv, int32_t *pg, int32_t inp)
{
    cpg_neuron_step_sat(k, pv, pg, CPG_SAT_ADD(k->ha, inp));
}
#endif
#endif

/* What a neuron's input reads of its sources. Jacobi: the previous update's outputs, copied to
 * prev[] before the update; Gauss-Seidel: out[] itself, updated in place, so lower-numbered
 * sources are this update's. */
#if CPG_ORDER_JACOBI
#define SOURCES_SNAPSHOT(s)                           \
    uint8_t prev[CPG_N_NEURONS];                      \
    {                                                 \
        uint8_t j_;                                   \
        for (j_ = 0; j_ < CPG_N_NEURONS; ++j_)        \
            prev[j_] = (s)->out[j_];                  \
    }
#define SOURCE_ON(j) (prev[(j)])
#else
#define SOURCES_SNAPSHOT(s)
#define SOURCE_ON(j) (s->out[(j)])
#endif

/* One network update (all neurons), spikes into `row` (bit i of byte i / 8: neuron i fired); the
 * fixed build also adds each spike's readout gains to the joints' input sums sig[] (zeroed by
 * the caller). */
#if defined(CPG_FORMAT_FIXED)
static void network_update(cpg_state_t *s, uint8_t *row, int32_t *sig)
{
    SOURCES_SNAPSHOT(s)
#if defined(CPG_AVR_NETWORK)
    cpg_avr_network_update(cpg_neuron_q, s->v, s->g, s->fire_steps, s->out, &SOURCE_ON(0), row, CPG_N_NEURONS, sig);
#else
    const cpg_neuron_q_t *k = cpg_neuron_q;
    int32_t *pv = s->v, *pg = s->g;
    uint32_t *pf = s->fire_steps;
    uint8_t *po = s->out, n, bit = 1;
    uint16_t l = 0;
    for (n = 0; n < CPG_N_NEURONS; ++n, ++k, ++pv, ++pg, ++pf, ++po) {
        int32_t inp = 0;
        uint32_t fired_ago;
        for (; l < k->link_end; ++l)   /* the links are stored neuron after neuron */
            if (SOURCE_ON(cpg_link_source[l]))
                inp += cpg_link_weight[l];
#if CPG_N_INPUTS > 0
        inp = CPG_SAT_ADD(inp, s->i_ext[n]);   /* equations.input_current: synaptic sum + external */
#endif
        neuron_step(k, pv, pg, inp);
        fired_ago = *pf;
        if (fired_ago < k->reset_steps)
            ++fired_ago;
        if (*pv > k->vthresh) {
            uint16_t u;
            *pv = k->c;
            *pg = CPG_SAT_ADD(*pg, k->ginc);
            fired_ago = 0;
            *po = 1;
            *row |= bit;
            for (u = k->spike_first; u < k->spike_first + k->spike_n; ++u)
                sig[cpg_q_spike_joint[u]] += cpg_q_spike_gain[u];
        } else {
            *po = 0;
        }
        if (k->has_reset && fired_ago >= k->reset_steps)
            *pg = 0;
        *pf = fired_ago;
        bit = (uint8_t)(bit << 1);
        if (bit == 0) {
            bit = 1;
            ++row;
        }
    }
#endif
}
#else
static void network_update(cpg_state_t *s, uint8_t *row)
{
    uint8_t i;
    uint16_t l;
    SOURCES_SNAPSHOT(s)
    for (i = 0; i < CPG_N_NEURONS; ++i) {
        const cpg_real_t h = CPG_H, half = CPG_HALF_H, sixth = CPG_SIXTH_H;
        const cpg_real_t a = cpg_a[i], b = cpg_b[i], d = cpg_d[i], tau = cpg_tau[i];
        cpg_real_t x = 0, v0 = s->v[i], g0 = s->g[i], vn, gn, tf;
        cpg_real_t k1, k2, k3, k4, l1, l2, l3, l4;
        uint8_t spk;
        for (l = cpg_link_first[i]; l < cpg_link_first[i + 1]; ++l)
            if (SOURCE_ON(cpg_link_source[l]))
                x += cpg_link_weight[l];
#if CPG_N_INPUTS > 0
        x = x + s->i_ext[i];   /* equations.input_current: synaptic sum + external */
#endif
#define DV(vv, gg) (a + x - b * (vv) - (gg) * ((vv) - d))
#define DG(gg) (-(gg) / tau)
#if CPG_JOINT_RK4
        k1 = DV(v0, g0);
        l1 = DG(g0);
        k2 = DV(v0 + half * k1, g0 + half * l1);
        l2 = DG(g0 + half * l1);
        k3 = DV(v0 + half * k2, g0 + half * l2);
        l3 = DG(g0 + half * l2);
        k4 = DV(v0 + h * k3, g0 + h * l3);
        l4 = DG(g0 + h * l3);
#else
        k1 = DV(v0, g0);
        k2 = DV(v0 + half * k1, g0);
        k3 = DV(v0 + half * k2, g0);
        k4 = DV(v0 + h * k3, g0);
        l1 = DG(g0);
        l2 = DG(g0 + half * l1);
        l3 = DG(g0 + half * l2);
        l4 = DG(g0 + h * l3);
#endif
#undef DV
#undef DG
        vn = v0 + sixth * (k1 + (cpg_real_t)2.0 * k2 + (cpg_real_t)2.0 * k3 + k4);
        gn = g0 + sixth * (l1 + (cpg_real_t)2.0 * l2 + (cpg_real_t)2.0 * l3 + l4);
        tf = s->t_fire[i] + h;
        spk = vn > cpg_vthresh[i];
        if (spk) {
            vn = cpg_c[i];
            gn = gn + cpg_ginc[i];
            tf = 0;
        }
        if (cpg_has_reset[i] && tf > cpg_t_reset[i])
            gn = 0;
        s->t_fire[i] = tf;
        s->v[i] = vn;
        s->g[i] = gn;
        s->out[i] = spk;
        if (spk)
            row[i >> 3] |= (uint8_t)(1u << (i & 7u));
    }
}
#endif

/* One filter sample per joint from the update's spikes (cpg.readout.filter's recursion). */
#if defined(CPG_FORMAT_FIXED)
static void readout_update(cpg_state_t *s, const int32_t *sigs)
{
    int32_t *px = s->fx, *py = s->fy, *pa = s->alpha1, *pk = s->gain1;
    uint16_t *pl = s->lasttime_steps, *pt = s->tspike_steps;
    uint8_t j;
    for (j = 0; j < CPG_N_JOINTS; ++j, ++px, ++py, ++pa, ++pk, ++pl, ++pt) {
        int32_t sig = sigs[j], x, y;   /* the summed gains of this update's spiking terms */
        if (sig != 0) {
            uint16_t n = *pt;
            *pt = 0;
            if (n != *pl) {
                *pl = n;
                if (cpg_q_ah[j] != 0 || cpg_q_bh[j] != 0)   /* else the gains do not depend on lasttime */
                    filter_gains(s, j);
            }
        } else if (*pt != UINT16_MAX) {
            ++*pt;
        }
        /* x += alpha1 (sig (1 + B lasttime) - x);  y += alpha2 (x - y) */
        x = *px;
        x = x - CPG_MULQ_N1(x, *pa, FA);
        if (sig != 0)
            x = CPG_SAT_ADD(x, CPG_MULQ24_SAT(sig, *pk));   /* B > 0: the gain grows with the interval */
        *px = x;
        y = *py;   /* y + alpha2 (x - y) lies between y and x (0 < alpha2 < 1) */
        *py = y + CPG_MULQ_N1(CPG_SAT_SUB(x, y), cpg_q_alpha2[j], FA);
    }
}
#else
static void readout_update(cpg_state_t *s)
{
    uint8_t j;
    uint16_t t;
    for (j = 0; j < CPG_N_JOINTS; ++j) {
        const cpg_real_t h = CPG_H, one = 1;
        cpg_real_t sig = 0, rc1, alpha1, alpha2 = cpg_alpha2[j];
        for (t = cpg_term_first[j]; t < cpg_term_first[j + 1]; ++t)
            sig += cpg_term_gain[t] * (cpg_real_t)s->out[cpg_term_neuron[t]];
        if (sig != 0) {
            s->lasttime[j] = s->tspike[j];
            s->tspike[j] = 0;
        } else {
            s->tspike[j] += h;
        }
        rc1 = (one + cpg_filter_a[j] * s->lasttime[j]) / cpg_two_pi_fc1[j];
        alpha1 = h / (rc1 + h);
        s->fx[j] = alpha1 * sig * (one + cpg_filter_b[j] * s->lasttime[j]) + (one - alpha1) * s->fx[j];
        s->fy[j] = alpha2 * s->fx[j] + (one - alpha2) * s->fy[j];
    }
}
#endif

/* Frozen scaling and limits: the tick's command per joint. */
static void commands(const cpg_state_t *s, cpg_tick_out_t *out)
{
    uint8_t j;
    out->clamped = 0;
    for (j = 0; j < CPG_N_JOINTS; ++j) {
        cpg_angle_t angle, cmd;
        int32_t q16;
#if defined(CPG_FORMAT_FIXED)
        /* in 64 bits: |y K| < 2^62, so mid + (y K) >> shift cannot wrap whatever the divisor; the
         * angle before the limits saturates at the int32 ends (+-32768 deg), which the limits
         * (inside +-32767 deg, checked by the exporter) then clamp exactly as float64 does */
        int32_t y = s->fy[j];
        int64_t a64;
        if (y >= 0)
            a64 = (int64_t)cpg_q_mid[j] + ((CPG_MUL64(y, cpg_q_kpos[j]) + ((int64_t)1 << (cpg_q_kpos_shift[j] - 1))) >> cpg_q_kpos_shift[j]);
        else
            a64 = (int64_t)cpg_q_mid[j] + ((CPG_MUL64(y, cpg_q_kneg[j]) + ((int64_t)1 << (cpg_q_kneg_shift[j] - 1))) >> cpg_q_kneg_shift[j]);
        angle = a64 > INT32_MAX ? INT32_MAX : a64 < INT32_MIN ? INT32_MIN : (int32_t)a64;
#else
        cpg_real_t y = s->fy[j];
        if (y >= 0)
            angle = cpg_mid[j] + cpg_half[j] * (y / cpg_scale_pos[j]);
        else
            angle = cpg_mid[j] + cpg_half[j] * (y / cpg_scale_neg[j]);
#endif
        cmd = angle < cpg_limit_lo[j] ? cpg_limit_lo[j] : angle;
        cmd = cmd > cpg_limit_hi[j] ? cpg_limit_hi[j] : cmd;
        if (cmd != angle)
            out->clamped |= (uint16_t)(1u << j);
        out->angle[j] = angle;
        out->command[j] = cmd;
#if defined(CPG_FORMAT_FIXED)
        q16 = cmd;
#else
        q16 = (int32_t)(cmd * (cpg_angle_t)65536.0 + (cmd >= 0 ? (cpg_angle_t)0.5 : (cpg_angle_t)-0.5));
#endif
        out->command_q16[j] = q16;
        out->pulse_us[j] = cpg_pulse_us(j, q16);
    }
}

void cpg_tick(cpg_state_t *s, cpg_tick_out_t *out)
{
    uint8_t k, b;
    for (k = 0; k < CPG_STEPS_PER_TICK; ++k)
        for (b = 0; b < CPG_SPIKE_BYTES; ++b)
            out->spikes[k][b] = 0;
    if (s->mode == CPG_MODE_PLAYBACK) {
        const int16_t *row = s->playback + (size_t)s->playback_row * CPG_N_JOINTS;
        uint8_t j;
        out->clamped = 0;
        for (j = 0; j < CPG_N_JOINTS; ++j) {
            /* the table's angles are clamped to the joint's limits like the network's commands:
             * a row outside the mechanical range never reaches the servo */
            int32_t q16 = (int32_t)row[j] * 65536 / 100;
#if defined(CPG_FORMAT_FIXED)
            cpg_angle_t angle = q16;
#else
            cpg_angle_t angle = (cpg_angle_t)row[j] / (cpg_angle_t)100;
#endif
            cpg_angle_t cmd = angle < cpg_limit_lo[j] ? cpg_limit_lo[j] : angle;
            cmd = cmd > cpg_limit_hi[j] ? cpg_limit_hi[j] : cmd;
            if (cmd != angle) {
                out->clamped |= (uint16_t)(1u << j);
#if defined(CPG_FORMAT_FIXED)
                q16 = cmd;
#else
                q16 = (int32_t)(cmd * (cpg_angle_t)65536.0 + (cmd >= 0 ? (cpg_angle_t)0.5 : (cpg_angle_t)-0.5));
#endif
            }
            out->angle[j] = angle;
            out->command[j] = cmd;
            out->command_q16[j] = q16;
            out->pulse_us[j] = cpg_pulse_us(j, q16);
        }
        s->playback_row = (uint16_t)((s->playback_row + 1u) % s->playback_rows);
        return;
    }
    for (k = 0; k < CPG_STEPS_PER_TICK; ++k) {
#if defined(CPG_FORMAT_FIXED)
        int32_t sig[CPG_N_JOINTS];
        uint8_t j;
        for (j = 0; j < CPG_N_JOINTS; ++j)
            sig[j] = 0;
        network_update(s, out->spikes[k], sig);
        readout_update(s, sig);
        if (cpg_sat_events != 0) {
            uint32_t n = s->saturations + cpg_sat_events;
            s->saturations = n < s->saturations ? UINT32_MAX : n;   /* itself saturating */
            cpg_sat_events = 0;
        }
#else
        network_update(s, out->spikes[k]);
        readout_update(s);
#endif
        ++s->step;
    }
    commands(s, out);
}
