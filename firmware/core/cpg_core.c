/* The tick path: network updates, filter, frozen scaling, limits, servo pulses.
 *
 * Float builds repeat the Python kernel's and filter's floating-point operations one
 * for one (cpg/sim/kernel.py, cpg/readout/filter.py): same expressions, same order,
 * coupling inputs summed from 0 in ascending source order. The fixed-point build uses
 * the exact RK4 solution of the split integrator's linear v equation (docs/firmware.md):
 *   z = h (b + g),  P(z) = 1 - z/2 + z^2/6 - z^3/24,  v' = v + (h (a + I + g d) - z v) P(z)
 * (G = h g in the neuron's own G format) and g' = g * gamma with gamma = RK4's decay factor for h/tau (a constant per neuron).
 * No libc beyond <stdint.h>/<stddef.h>; no floating point in the fixed build.
 */
#include "cpg_core.h"

#if defined(CPG_FORMAT_FIXED)
#include "cpg_fixed.h"

#define FZ 28                      /* z, h*g, P(z): Q28 (|z| < 8) */
#define ONE_Z ((int32_t)1 << FZ)
#define HALF_Z ((int32_t)1 << (FZ - 1))
#define SIXTH_Z ((int32_t)44739243)    /* round(2^28 / 6) */
#define TWENTYFOURTH_Z ((int32_t)11184811) /* round(2^28 / 24) */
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
    us = (int32_t)p[k] + (int32_t)(((int64_t)(angle_q16 - a[k]) * cpg_cal_slope_q16[joint][k] + ((int64_t)1 << 31)) >> 32);
    return (uint16_t)us;
}

/* One network update (all neurons), spikes into row `k` of out->spikes. */
static void network_update(cpg_state_t *s, uint8_t *row)
{
    uint8_t i;
    uint16_t l;
#if CPG_ORDER_JACOBI
    uint8_t prev[CPG_N_NEURONS];
    for (i = 0; i < CPG_N_NEURONS; ++i)
        prev[i] = s->out[i];
#define SOURCE_ON(j) (prev[(j)])
#else
    /* Gauss-Seidel: out[] is updated in place, so lower-numbered sources are this update's */
#define SOURCE_ON(j) (s->out[(j)])
#endif
    for (i = 0; i < CPG_N_NEURONS; ++i) {
#if defined(CPG_FORMAT_FIXED)
        int32_t inp = 0, z, p, e, vn, gn, v = s->v[i], g = s->g[i];
        uint32_t fired_ago;
        uint8_t spk;
        for (l = cpg_link_first[i]; l < cpg_link_first[i + 1]; ++l)
            if (SOURCE_ON(cpg_link_source[l]))
                inp += cpg_link_weight[l];
        if (g == 0) {
            /* no adaptation (IFA2 after t_reset, or never fired): z = h b, P(z) precomputed with
             * exactly the integer operations below, g d = 0 and g stays 0 */
            z = cpg_q_hb[i];
            p = cpg_q_p0[i];
            e = cpg_q_ha[i] + inp - CPG_MULQ(z, v, FZ);
            gn = 0;
        } else {
            /* G in Q28 for this update's products (G itself keeps its finer format) */
            int32_t g28 = (g + ((int32_t)1 << (cpg_q_gz_shift[i] - 1))) >> cpg_q_gz_shift[i];
            z = cpg_q_hb[i] + g28;
            p = SIXTH_Z - CPG_MULQ(z, TWENTYFOURTH_Z, FZ);
            p = CPG_MULQ(z, p, FZ) - HALF_Z;
            p = ONE_Z + CPG_MULQ(z, p, FZ);
            e = cpg_q_ha[i] + inp + CPG_MULQ(g28, cpg_q_d[i], FZ) - CPG_MULQ(z, v, FZ);
            gn = CPG_MULQ(g, cpg_q_gamma[i], FA);
        }
        vn = v + CPG_MULQ(e, p, FZ);
        fired_ago = s->fire_steps[i];
        if (fired_ago < cpg_reset_steps[i])
            ++fired_ago;
        spk = vn > cpg_q_vthresh[i];
        if (spk) {
            vn = cpg_q_c[i];
            gn = gn + cpg_q_ginc[i];
            fired_ago = 0;
        }
        if (cpg_has_reset[i] && fired_ago >= cpg_reset_steps[i])
            gn = 0;
        s->fire_steps[i] = fired_ago;
#else
        const cpg_real_t h = CPG_H, half = CPG_HALF_H, sixth = CPG_SIXTH_H;
        const cpg_real_t a = cpg_a[i], b = cpg_b[i], d = cpg_d[i], tau = cpg_tau[i];
        cpg_real_t x = 0, v0 = s->v[i], g0 = s->g[i], vn, gn, tf;
        cpg_real_t k1, k2, k3, k4, l1, l2, l3, l4;
        uint8_t spk;
        for (l = cpg_link_first[i]; l < cpg_link_first[i + 1]; ++l)
            if (SOURCE_ON(cpg_link_source[l]))
                x += cpg_link_weight[l];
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
#endif
        s->v[i] = vn;
        s->g[i] = gn;
        s->out[i] = spk;
        if (spk)
            row[i >> 3] |= (uint8_t)(1u << (i & 7u));
    }
#undef SOURCE_ON
}

/* One filter sample per joint from the update's spikes (cpg.readout.filter's recursion). */
static void readout_update(cpg_state_t *s)
{
    uint8_t j;
    uint16_t t;
    for (j = 0; j < CPG_N_JOINTS; ++j) {
#if defined(CPG_FORMAT_FIXED)
        int32_t sig = 0, x = s->fx[j];
        for (t = cpg_term_first[j]; t < cpg_term_first[j + 1]; ++t)
            if (s->out[cpg_term_neuron[t]])
                sig += cpg_term_gain[t];
        if (sig != 0) {
            uint16_t n = s->tspike_steps[j];
            s->tspike_steps[j] = 0;
            if (n != s->lasttime_steps[j]) {
                s->lasttime_steps[j] = n;
                if (cpg_q_ah[j] != 0 || cpg_q_bh[j] != 0)   /* else the gains do not depend on lasttime */
                    filter_gains(s, j);
            }
        } else if (s->tspike_steps[j] != UINT16_MAX) {
            ++s->tspike_steps[j];
        }
        /* x += alpha1 (sig (1 + B lasttime) - x);  y += alpha2 (x - y) */
        x = x - CPG_MULQ(x, s->alpha1[j], FA);
        if (sig != 0)
            x += CPG_MULQ(sig, s->gain1[j], FG1);
        s->fx[j] = x;
        s->fy[j] = s->fy[j] + CPG_MULQ(x - s->fy[j], cpg_q_alpha2[j], FA);
#else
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
#endif
    }
}

/* Frozen scaling and limits: the tick's command per joint. */
static void commands(const cpg_state_t *s, cpg_tick_out_t *out)
{
    uint8_t j;
    out->clamped = 0;
    for (j = 0; j < CPG_N_JOINTS; ++j) {
        cpg_angle_t angle, cmd;
        int32_t q16;
#if defined(CPG_FORMAT_FIXED)
        int32_t y = s->fy[j];
        if (y >= 0)
            angle = cpg_q_mid[j] + (int32_t)((CPG_MUL64(y, cpg_q_kpos[j]) + ((int64_t)1 << (cpg_q_kpos_shift[j] - 1))) >> cpg_q_kpos_shift[j]);
        else
            angle = cpg_q_mid[j] + (int32_t)((CPG_MUL64(y, cpg_q_kneg[j]) + ((int64_t)1 << (cpg_q_kneg_shift[j] - 1))) >> cpg_q_kneg_shift[j]);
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
            int32_t q16 = (int32_t)row[j] * 65536 / 100;
#if defined(CPG_FORMAT_FIXED)
            out->command[j] = q16;
#else
            out->command[j] = (cpg_angle_t)row[j] / (cpg_angle_t)100;
#endif
            out->angle[j] = out->command[j];
            out->command_q16[j] = q16;
            out->pulse_us[j] = cpg_pulse_us(j, q16);
        }
        s->playback_row = (uint16_t)((s->playback_row + 1u) % s->playback_rows);
        return;
    }
    for (k = 0; k < CPG_STEPS_PER_TICK; ++k) {
        network_update(s, out->spikes[k]);
        readout_update(s);
        ++s->step;
    }
    commands(s, out);
}
