# Shared by all rule files (config validation, reproducible timestamps, target lists).
import os
import subprocess

from cpg.config import validate_config
from cpg.errors import UserError

try:
    validate_config(config, workflow.source_path("../schemas/config.schema.yaml"), source="config/config.yaml")
except UserError as exc:
    raise WorkflowError(str(exc)) from None


def _commit_time():
    """The checkout's commit time: recordings made at one commit carry one start time."""
    try:
        out = subprocess.run(["git", "log", "-1", "--format=%ct"], capture_output=True, text=True, check=True)
        return out.stdout.strip() or "0"
    except (OSError, subprocess.CalledProcessError):
        return "0"


# MCAP recordings are byte-identical for identical runs when this is fixed (see docs/recordings.md).
os.environ.setdefault("SOURCE_DATE_EPOCH", _commit_time())

# Final outputs of every stage; each rule file appends its own, `rule all` asks for them.
STAGE_TARGETS = []
# Report fragments in report order; each stage file appends its section.html.
REPORT_SECTIONS = []
REPORT_HTML = "results/report/index.html"


def section_order(path):
    """Sort report fragments by the order named in config["report"]["sections"]."""
    stage = path.split("/")[1]
    order = config["report"]["sections"]
    return order.index(stage) if stage in order else len(order)
