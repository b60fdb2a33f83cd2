/* No on-chip CPG: START in CPG mode is refused with ERR_BAD_MODE (linked when the build has no core). */
#include "../link/link.h"

int link_core_neurons(void) { return 0; }
void link_core_reset(void) {}
void link_core_tick(int16_t cmd_centideg[LINK_JOINTS], uint64_t *spike_bits)
{
    (void)cmd_centideg;
    *spike_bits = 0;
}
