"""The config's cross-field check and where messages say a value came from (issue 15, item 3)."""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from cpg.errors import UserError
from cpg.io.config import Sources
from cpg.protocols.config import MIN_STEPS_PER_PERIOD, check_pipeline_config, validate_config

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "config.yaml"


@pytest.fixture(scope="module")
def shipped():
    return yaml.safe_load(CONFIG.read_text())


def set_key(config, path, value):
    node = config
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value


# the configs that passed `snakemake -n`, and the neighbours of each
CASES = [
    (("stage1", "extra_frequencies_hz"), [1000.0], "stage1.extra_frequencies_hz.0: 1000.0 Hz is too fast for the 2 ms step"),
    (("stage1", "frequencies_hz"), [0.5, math.nan], "stage1.frequencies_hz.1: nan is not a finite number"),
    (("human", "frequency_hz"), 1000.0, "human.frequency_hz: 1000.0 Hz is too fast"),
    (("human", "frequency_hz"), 2.0, "human.frequency_hz: 2.0 Hz, but hco: table07 is the thesis' 1.5 Hz oscillator"),
    (("stage1", "bounds", "b"), [1000.0, 0.0], "stage1.bounds.b: [1000.0, 0.0]: lower bound above upper bound"),
    (("stage2", "bounds", "tau"), [5.0, 0.002], "stage2.bounds.tau: [5.0, 0.002]: lower bound above upper bound"),
    (("canonical", "filter_tuning", "fc2_hz", "min"), 20.0, "canonical.filter_tuning.fc2_hz.min: 20.0 Hz is above max = 10.0 Hz"),
    (("half_centre", "single_neuron", "t_on_s"), 2.8, "half_centre.single_neuron.t_on_s: the input must switch on before it switches off"),
    (("half_centre", "single_neuron", "t_off_s"), 5.0, "half_centre.single_neuron.t_off_s: 5.0 s is after the run's end (duration_s = 3.0 s)"),
    (("gait", "samples_per_cycle"), 1000000000, "gait.samples_per_cycle: 1000000000 samples per cycle"),
    (("recording", "periods"), 1e9, "recording.periods: 1000000000.0 recorded periods at 0.5 Hz needs about"),
    (("report", "sections"), [], "report.sections: [] is not valid"),
    (("canonical", "network_filter", "fc1"), 1e12, "canonical.network_filter.fc1: cut-off 1000000000000.0 Hz is not below the Nyquist frequency 250 Hz"),
    (("canonical", "filter_demo", "settle_s"), 4.0, "canonical.filter_demo.settle_s: settling must end before the run does"),
    (("half_centre", "table07", "figure_s"), 5.0, "half_centre.table07.figure_s: 5.0 s is longer than the run"),
    (("half_centre", "nsga2", "window_ends_s"), [0.4, 0.3], "half_centre.nsga2.window_ends_s: the first window must end before the second"),
    (("stage1", "ga", "population"), 10**9, "stage1.ga.population: a population of 1000000000 over the 0.5 Hz window"),
    (("human", "sample_spacing_s"), 0.001, "human.sample_spacing_s: 0.001 s is shorter than the 0.002 s step"),
    (("stage1", "h_s"), 0.2, "stage1.frequencies_hz.0: 0.5 Hz is too fast for the 200 ms step"),
    (("stage1", "frequencies_hz"), [0.001], "stage1.frequencies_hz.0: 0.001 Hz is below 0.01 Hz"),
    # issue 27: what the firmware and physics jobs refused only once they ran
    (("firmware", "range_run_s"), 1e12, "firmware.range_run_s: 1000000000000.0 s is 1e+16 neuron updates of a 20-neuron"),
    (("firmware", "equivalence_s"), 1e9, "firmware.equivalence_s: 1000000000.0 s is 1e+13 neuron updates"),
    (("firmware", "range_run_s"), 1.0, "firmware.range_run_s: 1.0 s is shorter than one period of the slowest exported "
                                       "controller (0.5 Hz: 2 s)"),
    (("firmware", "plot_s"), 100.0, "firmware.plot_s: 100.0 s is longer than the equivalence run it plots"),
    (("physics", "model", "knee_range_deg"), [180, 60], "physics.model.knee_range_deg: must be [low, high] with low < high"),
    (("physics", "model", "knee_range_deg"), [60, 200], "physics.model.knee_range_deg: may not pass 180 (straight)"),
    (("hardware", "sweep", "settle_s"), 0.6, "hardware.sweep.settle_s: 0.6 s is not shorter than each hold"),
    (("hardware", "sweep", "hip_deg"), [30.0, -30.0], "hardware.sweep.hip_deg: [30.0, -30.0]: the lower end must be below"),
    (("hardware", "sweep", "knee_deg"), [110.0, 200.0], "hardware.sweep.knee_deg.1: 200.0 is not valid: greater than the maximum of 180"),
    (("hardware", "baud"), 10**9, "hardware.baud: 1000000000 is not valid: greater than the maximum of 4000000"),
    (("physics", "settle_s"), 100.0, "physics.settle_s: 100.0 s is not shorter than the run it settles "
                                     "(physics.validation.duration_s = 60.0 s)"),
]


@pytest.mark.parametrize("path, value, fragment", CASES, ids=[".".join(map(str, c[0])) + f"={c[1]!r}" for c in CASES])
def test_cross_field_problems_are_named(shipped, path, value, fragment):
    bad = copy.deepcopy(shipped)
    set_key(bad, path, value)
    with pytest.raises(UserError) as err:
        validate_config(bad, source="cfg.yaml")
    message = str(err.value)
    assert message.startswith("cfg.yaml: ") and "\n" not in message
    assert fragment in message, message


def test_stage2_frequency_needs_a_stage1_oscillator(shipped):
    bad = copy.deepcopy(shipped)
    bad["stage2"]["sweeps"]["custom_targets"]["frequencies_hz"] = [1.3]
    with pytest.raises(UserError, match=r"stage2\.sweeps\.custom_targets\.frequencies_hz\.0: 1\.3 Hz has no stage-1 "
                                        r"oscillator: add it to stage1\.extra_frequencies_hz"):
        validate_config(bad)


def test_human_stage1_oscillator_must_exist(shipped):
    bad = copy.deepcopy(shipped)
    bad["human"].update(hco="stage1", frequency_hz=1.3)
    with pytest.raises(UserError, match=r"human\.frequency_hz: 1\.3 Hz has no stage-1 oscillator \(hco: stage1\)"):
        validate_config(bad)
    bad["human"]["frequency_hz"] = 2.0  # on the grid: fine
    validate_config(bad)


def test_the_limits_are_where_the_docs_say(shipped):
    """f_max = 1 / (MIN_STEPS_PER_PERIOD h): the fastest allowed frequency passes, just above it fails."""
    f_max = 1.0 / (MIN_STEPS_PER_PERIOD * shipped["stage1"]["h_s"])
    ok = copy.deepcopy(shipped)
    ok["stage1"]["extra_frequencies_hz"] = [1.1, f_max]
    ok["canonical"]["frequencies_hz"] = [0.5]
    validate_config(ok)
    ok["stage1"]["extra_frequencies_hz"] = [1.1, f_max * 1.001]
    with pytest.raises(UserError, match="too fast"):
        validate_config(ok)


def test_sources_name_the_layer_that_gave_the_value():
    layers = [("config/config.yaml", {"a": {"b": 1, "c": 2}}), ("my.yaml", {"a": {"c": 3}}), ("--config", {"d": 4})]
    src = Sources(layers)
    assert src.of(["a", "b"]) == "config/config.yaml"
    assert src.of(["a", "c"]) == "my.yaml"
    assert src.of(["d"]) == "--config"


def test_messages_name_the_configfile_or_the_command_line(tmp_path):
    override = tmp_path / "mine.yaml"
    override.write_text("stage1:\n  extra_frequencies_hz: [1000]\n")
    with pytest.raises(UserError, match=rf"^{override}: stage1\.extra_frequencies_hz\.0: 1000 Hz is too fast"):
        check_pipeline_config(CONFIG, [override])
    with pytest.raises(UserError, match=r"^--config: human\.frequency_hz: 1000\.0 Hz is too fast"):
        check_pipeline_config(CONFIG, [], {"human": {"frequency_hz": "1e3"}})  # as Snakemake passes 1e3
    default = tmp_path / "config.yaml"
    default.write_text(CONFIG.read_text().replace("frequency_hz: 1.5", "frequency_hz: 1000", 1))
    with pytest.raises(UserError, match=rf"^{default}: human\.frequency_hz: 1000 Hz is too fast"):
        check_pipeline_config(default)
    # the value fixed by a later layer is not blamed on the default file
    fixed = tmp_path / "fixed.yaml"
    fixed.write_text("human:\n  frequency_hz: 1.5\n")
    assert check_pipeline_config(default, [fixed])["human"]["frequency_hz"] == 1.5


def test_duplicate_keys_in_a_configfile_are_refused(tmp_path):
    dup = tmp_path / "dup.yaml"
    dup.write_text("seed: 1\nseed: 2\n")
    with pytest.raises(UserError, match=rf"{dup}: not valid YAML at line 2, column 1: duplicate key 'seed'"):
        check_pipeline_config(CONFIG, [dup])


def test_exponent_spellings_in_a_configfile_are_numbers(tmp_path):
    mine = tmp_path / "mine.yaml"
    mine.write_text("stage1:\n  threshold_s2: 9e-6\n")
    assert check_pipeline_config(CONFIG, [mine])["stage1"]["threshold_s2"] == 9e-6


def snakemake_dry_run(*args):
    snakemake = Path(sys.executable).with_name("snakemake")
    return subprocess.run([str(snakemake), "-n", *args], cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_snakemake_dry_run_refuses_what_the_run_would_and_names_the_source(tmp_path):
    out = snakemake_dry_run("--config", "stage1={extra_frequencies_hz: [1000.0]}")
    assert out.returncode != 0
    text = out.stdout + out.stderr
    assert "--config: stage1.extra_frequencies_hz.0: 1000.0 Hz is too fast for the 2 ms step" in text
    assert "Traceback" not in text


def test_damaged_data_tables_named_by_the_config_stop_the_check(tmp_path, monkeypatch):
    """Input tables under data/ are read before any job: a UTF-16 table07 is named with its config key."""
    from cpg.io.config import check_data_files

    monkeypatch.chdir(tmp_path)
    (tmp_path / "data").mkdir()
    table = tmp_path / "data" / "t07.csv"
    table.write_bytes("vthresh,a\n0.4,10\n".encode("utf-16"))
    config = {"half_centre": {"table07": {"table": "data/t07.csv"}}, "other": "data/missing.csv"}
    with pytest.raises(UserError, match=r"^data/t07\.csv: .*UTF-16.* \(named by cfg\.yaml: half_centre\.table07\.table\)$"):
        check_data_files(config, "cfg.yaml")
    table.write_text("vthresh,a\n0.4,10\n")
    assert check_data_files(config, "cfg.yaml") == 1


def test_the_shipped_data_files_pass():
    import os

    from cpg.io.config import check_data_files

    here = os.getcwd()
    try:
        os.chdir(ROOT)
        assert check_data_files(yaml.safe_load(CONFIG.read_text())) >= 15
    finally:
        os.chdir(here)


def test_a_human_start_filter_outside_the_gas_search_space_is_refused_by_the_dry_run(tmp_path):
    """The GA's gene bounds keep fc below Nyquist (tests/test_gene_bounds.py); a start outside them would
    make the human job refuse it only after reading the gait cycle."""
    table = (ROOT / "data" / "thesis" / "table16_human_controller.csv").read_text().splitlines(True)
    bad = tmp_path / "table16.csv"
    bad.write_text("".join(line.replace("fc1_hz,15,", "fc1_hz,300,") for line in table))
    assert bad.read_text() != "".join(table)
    with pytest.raises(UserError, match=r"table16.csv: row \d+, column 'initial_hip_and_knee': fc1_hz = 300.0 Hz is "
                                         r"outside the GA's search space \(0, 250\) Hz"):
        check_pipeline_config(CONFIG, overrides={"human": {"initial_genes": str(bad)}})
