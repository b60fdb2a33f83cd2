"""``python -m cpg``: the same command line as the ``cpg`` script."""

from cpg.cli import console

console()
