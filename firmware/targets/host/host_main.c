/* Host runner: N ticks of the generated controller, printed for comparison with Python.
 *
 *   cpg_host TICKS ANGLES.csv SPIKES.csv [--playback TABLE.csv]
 * ANGLES.csv: tick,time_s,<joint>_deg... (the clamped commands, %.17g: exact for doubles)
 * and <joint>_pulse_us; SPIKES.csv: step,neuron (update index from the start of the run, neuron
 * name): the layout of `cpg angles`' angles.csv and spikes.csv.
 * With --playback, TABLE.csv (one row of centidegree integers per tick, joint order,
 * no header) is played instead of the network: the thesis' table mode.
 */
#include "cpg_core.h"
#include "hal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static double angle_deg(cpg_angle_t a)
{
#if defined(CPG_FORMAT_FIXED)
    return (double)a / 65536.0;
#else
    return (double)a;
#endif
}

static int16_t *read_table(const char *path, uint16_t *rows)
{
    FILE *f = fopen(path, "r");
    int16_t *t = NULL;
    size_t n = 0, cap = 0;
    long value;
    if (!f)
        return NULL;
    while (fscanf(f, " %ld%*[, \t\r\n]", &value) == 1) {
        if (n == cap) {
            cap = cap ? 2 * cap : 256;
            t = realloc(t, cap * sizeof *t);
            if (!t) { fclose(f); return NULL; }
        }
        t[n++] = (int16_t)value;
    }
    fclose(f);
    *rows = (uint16_t)(n / CPG_N_JOINTS);
    return t;
}

int main(int argc, char **argv)
{
    static cpg_state_t state;
    cpg_tick_out_t out;
    FILE *angles, *spikes;
    unsigned long ticks, i;
    int16_t *table = NULL;
    uint8_t j;
    if (argc != 4 && !(argc == 6 && strcmp(argv[4], "--playback") == 0)) {
        fprintf(stderr, "usage: %s TICKS ANGLES.csv SPIKES.csv [--playback TABLE.csv]\n", argv[0]);
        return 2;
    }
    ticks = strtoul(argv[1], NULL, 10);
    angles = fopen(argv[2], "w");
    spikes = fopen(argv[3], "w");
    if (!angles || !spikes) {
        fprintf(stderr, "%s: cannot open the output files\n", argv[0]);
        return 2;
    }
    hal_init();
    cpg_init(&state);
    if (argc == 6) {
        uint16_t rows = 0;
        table = read_table(argv[5], &rows);
        if (!table || cpg_playback_load(&state, table, rows) != 0 || cpg_set_mode(&state, CPG_MODE_PLAYBACK) != 0) {
            fprintf(stderr, "%s: %s: no table rows of %d angles\n", argv[0], argv[5], CPG_N_JOINTS);
            return 2;
        }
    }
    fprintf(angles, "tick,time_s");
    for (j = 0; j < CPG_N_JOINTS; ++j)
        fprintf(angles, ",%s_deg", cpg_joint_names[j]);
    for (j = 0; j < CPG_N_JOINTS; ++j)
        fprintf(angles, ",%s_pulse_us", cpg_joint_names[j]);
    fprintf(angles, "\n");
    fprintf(spikes, "step,neuron\n");
    for (i = 0; i < ticks; ++i) {
        unsigned long first = (unsigned long)(state.step - CPG_INIT_STEP);
        uint8_t k, n;
        cpg_tick(&state, &out);
        for (j = 0; j < CPG_N_JOINTS; ++j)
            hal_servo_write_us(cpg_servo_channel[j], out.pulse_us[j]);
        fprintf(angles, "%lu,%.17g", i, (double)(i + 1) * CPG_SERVO_TICK_S);
        for (j = 0; j < CPG_N_JOINTS; ++j)
            fprintf(angles, ",%.17g", angle_deg(out.command[j]));
        for (j = 0; j < CPG_N_JOINTS; ++j)
            fprintf(angles, ",%u", (unsigned)out.pulse_us[j]);
        fprintf(angles, "\n");
        for (k = 0; k < CPG_STEPS_PER_TICK; ++k)
            for (n = 0; n < CPG_N_NEURONS; ++n)
                if (out.spikes[k][n >> 3] & (1u << (n & 7u)))
                    fprintf(spikes, "%lu,%s\n", first + k, cpg_neuron_names[n]);
        hal_tick_wait();
    }
    fclose(angles);
    fclose(spikes);
    free(table);
    return 0;
}
