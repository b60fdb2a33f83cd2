/* The CPG controller core: one 20 ms servo tick of a spiking controller.
 *
 * Portable C99; the tick path uses nothing beyond <stdint.h> and <stddef.h>. The
 * controller's numbers come from the generated "cpg_params.h" / "cpg_params.c"
 * (`cpg firmware export`), which also choose the number format:
 *
 *   CPG_FORMAT_FLOAT64  double; the same operations in the same order as the Python
 *                       kernel (build with -ffp-contract=off, no fast-math): bit-identical
 *   CPG_FORMAT_FLOAT32  float; the same operations in single precision
 *   CPG_FORMAT_FIXED    int32 with per-quantity scales chosen by the exporter (see
 *                       docs/firmware.md); no floating point at all
 *
 * API (see firmware/README.md): cpg_init() loads the start-up state, cpg_tick() runs
 * CPG_STEPS_PER_TICK network updates and the readout and returns the tick's joint
 * commands, servo pulses and spikes; cpg_playback_load()/cpg_set_mode() switch to the
 * thesis' table-playback mode. The state is a plain struct: copy it to save/restore.
 * A controller with sensor inputs (format version 2, CPG_N_INPUTS > 0) also has cpg_inputs():
 * called between ticks with the sensor levels, it sets the external current of the next ticks.
 */
#ifndef CPG_CORE_H
#define CPG_CORE_H

#include <stddef.h>
#include <stdint.h>

#include "cpg_params.h"

#if defined(CPG_FORMAT_FIXED)
typedef int32_t cpg_real_t;   /* v in the neuron's Q format, g as G = h g in its own, filter in the joint's */
typedef int32_t cpg_angle_t;  /* Q16.16 degrees */
#elif defined(CPG_FORMAT_FLOAT32)
typedef float cpg_real_t;
typedef float cpg_angle_t;    /* degrees */
#elif defined(CPG_FORMAT_FLOAT64)
typedef double cpg_real_t;
typedef double cpg_angle_t;   /* degrees */
#else
#error "cpg_params.h must define one of CPG_FORMAT_FIXED, CPG_FORMAT_FLOAT32, CPG_FORMAT_FLOAT64"
#endif

#define CPG_SPIKE_BYTES ((CPG_N_NEURONS + 7) / 8)

#ifndef CPG_N_INPUTS
#define CPG_N_INPUTS 0               /* an open-loop controller: no input term at all */
#endif
#if defined(CPG_FORMAT_FIXED)
typedef int32_t cpg_level_t;         /* a sensor level in Q16.16 (switch 0/1, angle in degrees, drive) */
#else
typedef cpg_real_t cpg_level_t;
#endif

enum { CPG_MODE_NETWORK = 0, CPG_MODE_PLAYBACK = 1 };

/* The whole instance state at a tick boundary (docs/controller.md "startup.state"). */
typedef struct {
    cpg_real_t v[CPG_N_NEURONS];
    cpg_real_t g[CPG_N_NEURONS];
#if defined(CPG_FORMAT_FIXED)
    uint32_t fire_steps[CPG_N_NEURONS];   /* updates since the last spike (t_fire / h), saturating */
#else
    cpg_real_t t_fire[CPG_N_NEURONS];
#endif
    uint8_t out[CPG_N_NEURONS];           /* 1 = fired in the previous update */
    cpg_real_t fx[CPG_N_JOINTS];          /* filter stage 1 */
    cpg_real_t fy[CPG_N_JOINTS];          /* filter stage 2 */
#if defined(CPG_FORMAT_FIXED)
    uint16_t lasttime_steps[CPG_N_JOINTS];
    uint16_t tspike_steps[CPG_N_JOINTS];
    int32_t alpha1[CPG_N_JOINTS];         /* Q30, follows lasttime (cached: recomputed when it changes) */
    int32_t gain1[CPG_N_JOINTS];          /* alpha1 * (1 + B lasttime), Q24 */
#else
    cpg_real_t lasttime[CPG_N_JOINTS];
    cpg_real_t tspike[CPG_N_JOINTS];
#endif
    uint32_t step;                        /* updates done */
#if defined(CPG_FORMAT_FIXED)
    uint32_t saturations;                 /* additions/products of v, G or the filter saturated at int32 (cpg_fixed.h) */
#endif
#if CPG_N_INPUTS > 0
    cpg_real_t i_ext[CPG_N_NEURONS];      /* external current of each neuron (fixed: h I in its v format) */
    cpg_level_t in_previous[CPG_N_INPUTS];  /* each input's last level heard */
    uint8_t in_heard[CPG_N_INPUTS];       /* 1 once a level was heard (edges need two) */
    uint16_t in_pulse_left[CPG_N_INPUTS]; /* ticks its pulse still runs */
#endif
    uint8_t mode;                         /* CPG_MODE_NETWORK or CPG_MODE_PLAYBACK */
    uint16_t playback_row;
    uint16_t playback_rows;
    const int16_t *playback;              /* rows x CPG_N_JOINTS centidegrees, caller-owned */
} cpg_state_t;

/* What one tick produces. */
typedef struct {
    cpg_angle_t angle[CPG_N_JOINTS];      /* scaled readout before the limits (native format) */
    cpg_angle_t command[CPG_N_JOINTS];    /* joint commands: the angles clamped to the limits */
    int32_t command_q16[CPG_N_JOINTS];    /* the same in Q16.16 degrees (every format) */
    uint16_t pulse_us[CPG_N_JOINTS];      /* servo pulse widths from the calibration tables */
    uint16_t clamped;                     /* bit j: joint j's command was moved by its limits */
    uint8_t spikes[CPG_STEPS_PER_TICK][CPG_SPIKE_BYTES];  /* bit i of row k: neuron i fired in update k */
} cpg_tick_out_t;

/* Start-up state of the controller file (warm) or all zeros (cold); network mode. */
void cpg_init(cpg_state_t *s);
/* Recompute what the core caches from the state (the fixed build's filter gains) after
 * the caller wrote into it, e.g. restoring a saved or received state. */
void cpg_state_changed(cpg_state_t *s);
/* One servo tick: CPG_STEPS_PER_TICK updates (network mode) or the next table row (playback). */
void cpg_tick(cpg_state_t *s, cpg_tick_out_t *out);
/* Table playback: `rows` rows of CPG_N_JOINTS angles in centidegrees, played cyclically
 * from row 0. The table is not copied. Returns 0, or -1 for an empty table. */
int cpg_playback_load(cpg_state_t *s, const int16_t *centideg, uint16_t rows);
/* CPG_MODE_NETWORK or CPG_MODE_PLAYBACK; returns -1 (mode unchanged) for an unknown mode or no table. */
int cpg_set_mode(cpg_state_t *s, uint8_t mode);
#if CPG_N_INPUTS > 0
/* The sensor sample of the inputs (level[k], present[k] = 0: no reading) -> s->i_ext, held until
 * the next call: cpg.model.inputs.input_currents operation for operation (docs/controller.md). */
void cpg_inputs(cpg_state_t *s, const cpg_level_t *level, const uint8_t *present);
#endif
/* Servo pulse (us) for an angle (Q16.16 degrees) through joint j's calibration table. */
uint16_t cpg_pulse_us(uint8_t joint, int32_t angle_q16);

#endif /* CPG_CORE_H */
