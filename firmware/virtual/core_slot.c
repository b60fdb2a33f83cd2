/* One parameter set ("slot") of the on-chip CPG: a controller exported by `cpg firmware export`,
   compiled with its own generated cpg_params.h. cpg.hardware.virtual compiles this file once per
   slot with -DLINK_SLOT=k and a header that renames the core's symbols (cpg_tick -> slotk_cpg_tick,
   ...), so several exported controllers live in one firmware; core_link.c dispatches between them.
   slot_map.h (generated per slot): LINK_CORE_JOINT_INDEX (the controller's joint index for each
   link joint) and, for a controller with sensor inputs, LINK_CORE_INPUT_SOURCE (link_sensors.h's
   LINK_SRC_* of each input, in cpg_input_names[] order). */
#include "../link/link.h"
#include "../link/sensors.h"
#include "cpg_core.h"
#include "slot_map.h"

#define SLOT_CAT2(a, b, c) a##b##_##c
#define SLOT_CAT(a, b, c) SLOT_CAT2(a, b, c)
#define SLOT_FN(name) SLOT_CAT(link_slot, LINK_SLOT, name)

int SLOT_FN(neurons)(void);
void SLOT_FN(reset)(void);
void SLOT_FN(tick)(const link_sensors_t *heard, int16_t cmd_centideg[LINK_JOINTS], uint64_t *spike_bits);

static cpg_state_t state;
static cpg_tick_out_t out;
static const uint8_t joint_index[LINK_JOINTS] = LINK_CORE_JOINT_INDEX;

int SLOT_FN(neurons)(void) { return CPG_N_NEURONS; }

void SLOT_FN(reset)(void) { cpg_init(&state); }

#if CPG_N_INPUTS > 0
static const uint8_t input_source[CPG_N_INPUTS] = LINK_CORE_INPUT_SOURCE;

/* The levels of the controller's inputs from a reading (docs/hardware.md, "Closed loop on the chip"). */
static void hear(const link_sensors_t *s)
{
    cpg_level_t level[CPG_N_INPUTS];
    uint8_t present[CPG_N_INPUTS];
    for (uint8_t k = 0; k < CPG_N_INPUTS; ++k) {
        uint8_t src = input_source[k];
        present[k] = s != 0;
        if (!s) {
            level[k] = 0;
            continue;
        }
#if defined(CPG_FORMAT_FIXED)
        if (src < 4)
            level[k] = ((s->switches >> src) & 1u) ? 65536 : 0;
        else if (src == LINK_SRC_DRIVE)
            level[k] = s->drive_q16;
        else
            level[k] = link_adc_q16(s->neutral_cdeg[src & 3], s->adc[src & 3]);
#else
        if (src < 4)
            level[k] = ((s->switches >> src) & 1u) ? (cpg_level_t)1 : (cpg_level_t)0;
        else if (src == LINK_SRC_DRIVE)
            level[k] = (cpg_level_t)((double)s->drive_q16 / 65536.0);
        else
            level[k] = (cpg_level_t)link_adc_deg(s->neutral_cdeg[src & 3], s->adc[src & 3]);
#endif
    }
    cpg_inputs(&state, level, present);
}
#endif

void SLOT_FN(tick)(const link_sensors_t *heard, int16_t cmd_centideg[LINK_JOINTS], uint64_t *spike_bits)
{
#if CPG_N_INPUTS > 0
    hear(heard);
#else
    (void)heard;
#endif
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
