"""Every `cpg` sub-command's options: help on each, one name per concept, old names as warned aliases.

The parser is walked as argparse built it (every sub-command and nested action), so a new
command or option is checked without editing this file.
"""

from __future__ import annotations

import argparse

import pytest

from cpg.cli import build_parser, main
from cpg.commands.common import NUMBER_FORMATS, DeprecatedAlias

#: The one name of each concept, and spellings of it that must not appear as an option of their own
#: (an old spelling may live on only as a `DeprecatedAlias`).
CONCEPTS = {
    "--number-format": {"--dtype", "--format", "--core-format", "--precision", "--arithmetic", "--numeric-format"},
    "--out": {"--output", "--outdir", "--out-dir", "--output-dir", "--output-directory", "-o"},
    "--duration": {"--seconds", "--time", "--length", "--run-time", "--duration-s", "-t"},
    "--config": {"--configfile", "--config-file", "--cfg", "--physics-config"},
    "--sensor-seed": {"--plant-seed", "--noise-seed"},
    "--port": {"--device", "--serial", "--tty"},
    "--pitch": {"--reading", "--pole"},
}


def _walk(parser: argparse.ArgumentParser, path: tuple[str, ...] = ("cpg",)):
    """(path, parser) of the top parser and every sub-parser below it."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk(sub, path + (name,))


def _options():
    for path, parser in _walk(build_parser()):
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
                continue
            yield path, parser, action


def test_the_walk_sees_every_command():
    commands = {p[1] for p, _ in _walk(build_parser()) if len(p) > 1}
    assert {"simulate", "angles", "firmware", "hw", "physics"} <= commands
    assert {("cpg", "hw", "calibrate"), ("cpg", "firmware", "export")} <= {p for p, _ in _walk(build_parser())}


def test_every_option_and_sub_command_has_help():
    missing = []
    for path, parser, action in _options():
        if isinstance(action, DeprecatedAlias):
            continue
        if isinstance(action, argparse._SubParsersAction):
            missing += [" ".join(path + (c.dest,)) for c in action._choices_actions if not c.help]
            continue
        if not action.help or action.help == argparse.SUPPRESS:
            missing.append(" ".join(path) + " " + (action.option_strings[0] if action.option_strings else action.dest))
    assert missing == []


def test_one_name_per_concept():
    spelled = []
    for path, parser, action in _options():
        if isinstance(action, DeprecatedAlias):
            assert action.new_option in parser._option_string_actions, (path, action.option_strings)
            assert parser._option_string_actions[action.new_option].dest == action.dest
            continue
        for concept, others in CONCEPTS.items():
            spelled += [(" ".join(path), s, concept) for s in action.option_strings if s in others]
    assert spelled == [], "use the concept's one name (an old one only as a DeprecatedAlias)"


def test_one_option_name_has_one_meaning():
    """The same option name takes the same values (choices) in every command that has it."""
    seen: dict[str, set] = {}
    for _, _, action in _options():
        if action.option_strings and not isinstance(action, DeprecatedAlias):
            seen.setdefault(action.option_strings[0], set()).add(tuple(action.choices or ()))
    assert {name: c for name, c in seen.items() if len(c) > 1} == {}
    assert seen["--number-format"] == {NUMBER_FORMATS}


def test_one_option_name_shows_one_placeholder():
    """`--duration S` and `--out DIR` read the same in every command's usage line."""
    seen: dict[str, set] = {}
    for _, _, action in _options():
        if action.option_strings and action.nargs != 0 and not isinstance(action, DeprecatedAlias):
            seen.setdefault(action.option_strings[0], set()).add(str(action.metavar))
    assert {name: m for name, m in seen.items() if len(m) > 1} == {}
    assert seen["--duration"] == {"S"} and seen["--out"] == {"DIR"}


def test_number_format_values_are_the_backends_and_the_firmwares():
    from cpg.firmware.export import FORMATS
    from cpg.sim.backends import DTYPES

    assert set(NUMBER_FORMATS) == set(DTYPES) == set(FORMATS)


@pytest.mark.parametrize("argv, old, value", [
    (["angles", "C", "--duration", "1", "--out", "o", "--dtype", "float32"], "--dtype", "float32"),
    (["firmware", "export", "C", "--out", "o", "--format", "fixed"], "--format", "fixed"),
    (["hw", "virtual", "--core-format", "float64"], "--core-format", "float64"),
])
def test_old_names_still_work_and_say_the_new_one(argv, old, value, capsys):
    args = build_parser().parse_args(argv)
    assert args.number_format == value
    assert capsys.readouterr().err == f"cpg: {old} is deprecated, use --number-format\n"


@pytest.mark.parametrize("old, new, dest, value", [("--plant-seed", "--sensor-seed", "plant_seed", 7),
                                                   ("--physics-config", "--config", "physics_config", "c.yaml")])
def test_hw_physics_plant_options_have_cpg_physics_names(old, new, dest, value, capsys):
    """`cpg hw`'s physics plant and `cpg physics` name the sensor noise seed and the config file alike."""
    for spelling in (new, old):
        args = build_parser().parse_args(["hw", "virtual", "--plant", "physics", spelling, str(value)])
        assert getattr(args, dest) == value
    assert capsys.readouterr().err == f"cpg: {old} is deprecated, use {new}\n"
    physics = {a.dest for a in build_parser()._subparsers._group_actions[0].choices["physics"]._actions}
    assert {"sensor_seed", "config"} <= physics


def test_new_name_is_silent_and_help_names_the_alias(capsys):
    args = build_parser().parse_args(["angles", "C", "--duration", "1", "--out", "o", "--number-format", "fixed"])
    assert args.number_format == "fixed" and capsys.readouterr().err == ""
    assert main(["angles", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--number-format {float64,float32,fixed}" in text and "--dtype: deprecated alias" in text
    assert "--dtype {" not in text  # the alias is not listed as an option of its own


def test_a_required_renamed_option_is_still_required(capsys):
    code = main(["firmware", "export", "C", "--out", "o"])
    err = capsys.readouterr().err
    assert code == 2 and "required" in err and "--number-format" in err and len(err.splitlines()) == 1


class _Log:
    """A non-terminal stream (a log file)."""

    def __init__(self):
        self.text = ""

    def write(self, s):
        self.text += s

    def flush(self):
        pass

    def isatty(self):
        return False


def test_progress_in_a_log_is_plain_lines_after_the_delay():
    from cpg.commands.common import Progress

    clock = [0.0]
    log = _Log()
    bar = Progress(100, "run", stream=log, delay_s=2.0, log_interval_s=10.0)
    bar._time, bar.start = (lambda: clock[0]), 0.0
    bar(10)
    assert log.text == ""  # a short run says nothing
    for t, done in ((3.0, 30), (5.0, 50), (13.0, 90)):
        clock[0] = t
        bar(done)
    assert log.text == "run: 30 %, 3 s, 7 s left\nrun: 90 %, 13 s, 1 s left\n"  # every 10 s, no \r
    bar.close()
    assert log.text.endswith("left\n")


def test_a_silent_step_is_named_only_when_it_takes_long():
    import time

    from cpg.commands.common import Progress

    log = _Log()
    with Progress.status("quick", stream=log, delay_s=5.0):
        pass
    assert log.text == ""
    with Progress.status("writing x.mcap", stream=log, delay_s=0.0):
        time.sleep(0.05)
    assert log.text.startswith("writing x.mcap ...\nwriting x.mcap: done in ")
    log.text = ""
    with pytest.raises(KeyError), Progress.status("failing", stream=log, delay_s=0.0):
        time.sleep(0.05)
        raise KeyError
    assert log.text == "failing ...\n"  # no "done" for a step that failed


def test_the_docs_use_the_new_names():
    """Every command line the docs show uses the option names of today (the old ones print a warning)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    pages = [root / "README.md", root / "firmware" / "README.md", *sorted((root / "docs").glob("*.md"))]
    stale = []
    for page in pages:
        for n, line in enumerate(page.read_text().splitlines(), 1):
            if "cpg " in line or "--" in line:
                old = [o for o in ("--dtype ", "--core-format ") if o in line]
                if "firmware export" in line and "--format " in line:
                    old.append("--format ")
                stale += [f"{page.relative_to(root)}:{n}: {o.strip()}" for o in old if "formerly" not in line
                          and "old name" not in line and "old `" not in line]
    assert stale == []


def test_worded_progress_in_a_log_is_stripped_and_thinned():
    from cpg.commands.common import Progress

    log = _Log()
    say = Progress.text(stream=log, log_interval_s=3600.0)
    say("\rrun: 1 s, 50 samples   ")
    say("\rrun: 2 s, 100 samples   ")  # within the interval: left out
    say("   ")
    assert log.text == "run: 1 s, 50 samples\n"
