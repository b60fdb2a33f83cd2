"""The `cpg` command line: one entry point, one module per sub-command.

Each module in `cpg.commands` that defines ``NAME``, ``HELP``, ``add_arguments(parser)``
and ``run(args) -> int`` is a sub-command, discovered automatically (so adding a command
never means editing this file; `cpg.commands.common` holds the options they share).

Exit status, as the usual Unix tools have it: 0 success; 1 a runtime error (a bad input
file, a run that diverges, an unwritable output: `UserError`, `NetworkError`); 2 a usage
error (argparse's own, or an option value or combination that cannot be used:
`UsageError`); 130 interrupted with Ctrl-C. Every error is one line on stderr, and an
interrupted or failed command leaves no half-written output (`cpg.io.csv.atomic_path`).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import os
import sys

from cpg import __version__, commands
from cpg.commands.common import check_required_renamed, forget_created_dirs
from cpg.errors import UsageError, UserError
from cpg.model.network import NetworkError

EXIT_RUNTIME = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


def _command_modules():
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            module = importlib.import_module(f"{commands.__name__}.{info.name}")
            if hasattr(module, "NAME") and hasattr(module, "run"):
                yield module


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (the full usage is in --help)."""

    def error(self, message: str):  # noqa: D401 - argparse hook
        self.exit(EXIT_USAGE, f"{self.prog}: error: {_one_line(message)} (see {self.prog} --help)\n")

    def parse_known_args(self, args=None, namespace=None):
        # sub-parsers are made of this class too: each checks its own renamed required options
        namespace, extras = super().parse_known_args(args, namespace)
        check_required_renamed(self, namespace)
        return namespace, extras


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="cpg",
        description="Spiking CPGs for the RedBot biped: simulate network files, run controllers into joint angles, "
                    "in the contact model, as C firmware and on the (virtual) robot.",
        epilog="Every command takes --help. One name per concept in all of them: --out DIR, --duration S, "
               "--number-format float64|float32|fixed, --mcap/--rrd/--no-record.",
    )
    parser.add_argument("--version", action="version", version=f"cpg {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in _command_modules():
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help/--version (0) or a usage error (2)
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    except KeyboardInterrupt:
        print("cpg: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    prefix = f"cpg {args.command}"
    failed = True
    try:
        code = int(args._run(args) or 0)
        failed = False
        return code
    except UsageError as exc:
        print(f"{prefix}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except (UserError, NetworkError) as exc:
        print(f"{prefix}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_RUNTIME
    except KeyboardInterrupt:
        print(f"{prefix}: interrupted (no output file was left half-written)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except MemoryError:
        print(f"{prefix}: error: out of memory (see docs/input_checks.md: runs are estimated first; "
              "this one was not)", file=sys.stderr)
        return EXIT_RUNTIME
    finally:
        forget_created_dirs(remove_empty=failed)


def console() -> None:
    """The `cpg` script and `python -m cpg`: `main`, then the exit code.

    After a handled Ctrl-C the process leaves at once with 130: measured here, about half the
    time the interpreter's shutdown otherwise turned the clean exit into a kill by SIGINT (-2).
    Every output file is already closed or removed when `main` returns.
    """
    code = main()
    if code == EXIT_INTERRUPTED:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    console()
