"""``python -m cpg``: the same command line as the ``cpg`` script."""

import sys

from cpg.cli import main

sys.exit(main())
