/* Shared-library face of the core for Python (ctypes): cpg.firmware's backend "c".
 *
 * The state is an opaque block of cpg_lib_state_size() bytes owned by the caller;
 * copying the block saves and restores an instance.
 */
#include "cpg_core.h"

size_t cpg_lib_state_size(void) { return sizeof(cpg_state_t); }
int cpg_lib_n_neurons(void) { return CPG_N_NEURONS; }
int cpg_lib_n_joints(void) { return CPG_N_JOINTS; }
int cpg_lib_steps_per_tick(void) { return CPG_STEPS_PER_TICK; }
void cpg_lib_init(void *state) { cpg_init((cpg_state_t *)state); }
/* how many additions/products of v, G or the filter saturated since cpg_init (fixed build; 0 otherwise) */
uint32_t cpg_lib_saturations(const void *state)
{
#if defined(CPG_FORMAT_FIXED)
    return ((const cpg_state_t *)state)->saturations;
#else
    (void)state;
    return 0;
#endif
}

int cpg_lib_n_inputs(void) { return CPG_N_INPUTS; }

/* The sensor sample (one double per input, present[k] = 0: no reading) -> cpg_inputs(); fixed: Q16.16. */
void cpg_lib_inputs(void *state, const double *level, const uint8_t *present)
{
#if CPG_N_INPUTS > 0
    cpg_level_t lv[CPG_N_INPUTS];
    uint8_t k;
    for (k = 0; k < CPG_N_INPUTS; ++k)
#if defined(CPG_FORMAT_FIXED)
        lv[k] = present[k] ? (int32_t)(level[k] * 65536.0 + (level[k] >= 0 ? 0.5 : -0.5)) : 0;
#else
        lv[k] = present[k] ? (cpg_level_t)level[k] : 0;
#endif
    cpg_inputs((cpg_state_t *)state, lv, present);
#else
    (void)state;
    (void)level;
    (void)present;
#endif
}

/* No sample heard yet: the inputs' memory (levels, running pulses) and the external current at 0. */
void cpg_lib_reset_inputs(void *state)
{
#if CPG_N_INPUTS > 0
    cpg_state_t *s = (cpg_state_t *)state;
    uint8_t k;
    for (k = 0; k < CPG_N_NEURONS; ++k)
        s->i_ext[k] = 0;
    for (k = 0; k < CPG_N_INPUTS; ++k) {
        s->in_previous[k] = 0;
        s->in_heard[k] = 0;
        s->in_pulse_left[k] = 0;
    }
#else
    (void)state;
#endif
}

/* n ticks: angles before and commands after the limits (n x joints, degrees), raster (n*steps x neurons, 0/1). */
void cpg_lib_run(void *state, uint32_t n, double *angles, double *commands, uint8_t *raster)
{
    cpg_tick_out_t out;
    uint32_t i;
    uint8_t j, k, m;
    for (i = 0; i < n; ++i) {
        cpg_tick((cpg_state_t *)state, &out);
        for (j = 0; j < CPG_N_JOINTS; ++j) {
#if defined(CPG_FORMAT_FIXED)
            angles[(size_t)i * CPG_N_JOINTS + j] = (double)out.angle[j] / 65536.0;
            commands[(size_t)i * CPG_N_JOINTS + j] = (double)out.command[j] / 65536.0;
#else
            angles[(size_t)i * CPG_N_JOINTS + j] = (double)out.angle[j];
            commands[(size_t)i * CPG_N_JOINTS + j] = (double)out.command[j];
#endif
        }
        for (k = 0; k < CPG_STEPS_PER_TICK; ++k)
            for (m = 0; m < CPG_N_NEURONS; ++m)
                raster[((size_t)i * CPG_STEPS_PER_TICK + k) * CPG_N_NEURONS + m] =
                    (uint8_t)((out.spikes[k][m >> 3] >> (m & 7u)) & 1u);
    }
}

/* The state as doubles (v, g, t_fire per neuron; x, y, lasttime, tspike per joint). */
#if defined(CPG_FORMAT_FIXED)
static double pow2(int e)
{
    double r = 1.0;
    for (; e > 0; --e)
        r *= 2.0;
    for (; e < 0; ++e)
        r *= 0.5;
    return r;
}
#define V_TO_D(i, x) ((double)(x) * pow2(-(int)cpg_q_v_frac[i]))
#define G_TO_D(i, x) ((double)(x) * pow2(-(int)cpg_q_g_frac[i]) / CPG_STEP_S)
#define F_TO_D(j, x) ((double)(x) * pow2(-(int)cpg_q_filter_frac[j]))
#define ROUND(x) ((int32_t)((x) >= 0 ? (x) + 0.5 : (x) - 0.5))
#endif

void cpg_lib_get_state(const void *state, uint32_t *step, double *v, double *g, double *t_fire, uint8_t *out,
                       double *x, double *y, double *lasttime, double *tspike)
{
    const cpg_state_t *s = (const cpg_state_t *)state;
    uint8_t i;
    *step = s->step;
    for (i = 0; i < CPG_N_NEURONS; ++i) {
#if defined(CPG_FORMAT_FIXED)
        v[i] = V_TO_D(i, s->v[i]);
        g[i] = G_TO_D(i, s->g[i]);
        t_fire[i] = (double)s->fire_steps[i] * CPG_STEP_S;
#else
        v[i] = (double)s->v[i];
        g[i] = (double)s->g[i];
        t_fire[i] = (double)s->t_fire[i];
#endif
        out[i] = s->out[i];
    }
    for (i = 0; i < CPG_N_JOINTS; ++i) {
#if defined(CPG_FORMAT_FIXED)
        x[i] = F_TO_D(i, s->fx[i]);
        y[i] = F_TO_D(i, s->fy[i]);
        lasttime[i] = (double)s->lasttime_steps[i] * CPG_STEP_S;
        tspike[i] = (double)s->tspike_steps[i] * CPG_STEP_S;
#else
        x[i] = (double)s->fx[i];
        y[i] = (double)s->fy[i];
        lasttime[i] = (double)s->lasttime[i];
        tspike[i] = (double)s->tspike[i];
#endif
    }
}

void cpg_lib_set_state(void *state, uint32_t step, const double *v, const double *g, const double *t_fire,
                       const uint8_t *out, const double *x, const double *y, const double *lasttime,
                       const double *tspike)
{
    cpg_state_t *s = (cpg_state_t *)state;
    uint8_t i;
    s->step = step;
    for (i = 0; i < CPG_N_NEURONS; ++i) {
#if defined(CPG_FORMAT_FIXED)
        s->v[i] = ROUND(v[i] * pow2(cpg_q_v_frac[i]));
        s->g[i] = ROUND(g[i] * CPG_STEP_S * pow2(cpg_q_g_frac[i]));
        s->fire_steps[i] = (uint32_t)(t_fire[i] / CPG_STEP_S + 0.5);
#else
        s->v[i] = (cpg_real_t)v[i];
        s->g[i] = (cpg_real_t)g[i];
        s->t_fire[i] = (cpg_real_t)t_fire[i];
#endif
        s->out[i] = out[i] ? 1u : 0u;
    }
    for (i = 0; i < CPG_N_JOINTS; ++i) {
#if defined(CPG_FORMAT_FIXED)
        s->fx[i] = ROUND(x[i] * pow2(cpg_q_filter_frac[i]));
        s->fy[i] = ROUND(y[i] * pow2(cpg_q_filter_frac[i]));
        s->lasttime_steps[i] = (uint16_t)(lasttime[i] / CPG_STEP_S + 0.5);
        s->tspike_steps[i] = (uint16_t)(tspike[i] / CPG_STEP_S + 0.5);
#else
        s->fx[i] = (cpg_real_t)x[i];
        s->fy[i] = (cpg_real_t)y[i];
        s->lasttime[i] = (cpg_real_t)lasttime[i];
        s->tspike[i] = (cpg_real_t)tspike[i];
#endif
    }
    cpg_state_changed(s);
}
