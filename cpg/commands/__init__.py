"""Sub-commands of the `cpg` CLI, one module each (see `cpg.cli`)."""
