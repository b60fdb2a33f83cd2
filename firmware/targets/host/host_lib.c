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
