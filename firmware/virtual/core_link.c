/* The link's on-chip CPG on top of the firmware core (firmware/core/cpg_core.h, helper of
   `cpg firmware export`): one cpg_tick per servo tick, commands to centidegrees in the link's
   joint order (LINK_CORE_JOINT_INDEX from the generated core_map.h), spikes OR-ed over the tick. */
#include "../link/link.h"
#include "cpg_core.h"
#include "core_map.h"

static cpg_state_t state;
static cpg_tick_out_t out;
static const uint8_t joint_index[LINK_JOINTS] = LINK_CORE_JOINT_INDEX;

int link_core_neurons(void) { return CPG_N_NEURONS; }

void link_core_reset(void) { cpg_init(&state); }

void link_core_tick(int16_t cmd_centideg[LINK_JOINTS], uint64_t *spike_bits)
{
    cpg_tick(&state, &out);
    for (uint8_t j = 0; j < LINK_JOINTS; j++) {
        int64_t q16 = out.command_q16[joint_index[j]];  /* Q16.16 degrees -> centidegrees, rounded */
        int64_t cdeg = (q16 * 100 + (q16 >= 0 ? 32768 : -32768)) / 65536;
        /* saturated to int16 (+-327.67 deg; the link then clamps to the mechanical stops) */
        cmd_centideg[j] = (int16_t)(cdeg > INT16_MAX ? INT16_MAX : cdeg < INT16_MIN ? INT16_MIN : cdeg);
    }
    uint64_t bits = 0;
    for (uint16_t k = 0; k < CPG_STEPS_PER_TICK; k++)
        for (uint16_t i = 0; i < CPG_N_NEURONS && i < 64; i++)
            if (out.spikes[k][i / 8] & (1u << (i % 8)))
                bits |= (uint64_t)1 << i;
    *spike_bits = bits;
}
