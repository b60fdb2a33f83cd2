/* No on-chip CPG: START in CPG mode and LOAD_PARAMS are refused with ERR_BAD_MODE (linked when the build has no core). */
#include "../link/link.h"

int link_core_neurons(void) { return 0; }
uint8_t link_core_slot(void) { return 0; }
void link_core_reset(void) {}
void link_core_init(void) {}
int link_core_load(uint8_t slot, uint32_t id, uint8_t running)
{
    (void)slot;
    (void)id;
    (void)running;
    return ERR_BAD_MODE;
}
int link_core_tick(const link_sensors_t *now, int16_t cmd_centideg[LINK_JOINTS], uint64_t *spike_bits)
{
    (void)now;
    (void)cmd_centideg;
    *spike_bits = 0;
    return 0;
}
