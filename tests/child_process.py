"""Child processes that a test interrupts with SIGINT, started as a terminal's Ctrl-C would find them."""

import contextlib
import signal
import subprocess


def interruptible() -> None:
    """`preexec_fn` for such children: SIGINT at its default disposition and not blocked.

    A child inherits its parent's ignored signals and signal mask. Once, in a fresh-clone CI
    run, every such child of one pytest worker let SIGINT pass unseen (the runs ended on their
    own or timed out), so the three Ctrl-C tests failed for a reason outside the program.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@contextlib.contextmanager
def interruptible_child(cmd, **popen_kwargs):
    """`subprocess.Popen(cmd)` with `interruptible`, killed if the test ends (or fails) while it still runs."""
    proc = subprocess.Popen(cmd, preexec_fn=interruptible, **popen_kwargs)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
