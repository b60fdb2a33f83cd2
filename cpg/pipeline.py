"""Glue for the Snakemake scripts: logging to the rule's log file and thread count.

Every `workflow/scripts/*.py` starts with ``log = setup(snakemake)``: stdout and
stderr go to the rule's log (progress lines included), numba uses the rule's threads.
"""

from __future__ import annotations

import sys
import time
from typing import Any, Callable


def setup(smk: Any) -> Callable[[str], None]:
    if smk.log:
        stream = open(smk.log[0], "w", buffering=1)
        sys.stdout = stream
        sys.stderr = stream
    import numba

    numba.set_num_threads(max(1, min(int(smk.threads), numba.config.NUMBA_NUM_THREADS)))
    start = time.perf_counter()

    def log(message: str) -> None:
        print(f"[{time.perf_counter() - start:8.2f} s] {message}", flush=True)

    return log
