"""One recorder for every run (simulated, firmware, physics or on hardware): MCAP for Foxglove, .rrd for rerun.

The package by concern: `metadata` (provenance, start time), `checks` (argument checks),
`writer` (`Recorder`, `record_simulation`), `mcap_sink` and `rrd_sink` (the two file
formats, written atomically through `files`), `foxglove` (the stick figure as
foxglove.SceneUpdate primitives), `joint_states` (foxglove.JointStates and the link frames
as foxglove.FrameTransforms, encoded by foxglove-sdk), `standard` (the sensor and contact
topics every body shares), `blueprint` and `style` (the rerun viewer's layout,
colours and ranges), `reader` (`read_mcap`, damage reports) and `rrd` (reading .rrd
files through rerun's own API and comparing two of them). Topics, fields and entities
are documented in docs/recordings.md.
"""

from .joint_states import DEFAULT_ROLE, ROLES, TRANSFORMS_TOPIC, joint_states_topic
from .metadata import SOURCES, config_hash, run_metadata, start_time
from .reader import Recording, Series, Spikes, Traces, read_mcap
from .rrd import rrd_differences, rrd_equal
from .standard import CONTACTS, SENSORS, SWITCHES
from .writer import Recorder, record_simulation

__all__ = [
    "Recorder",
    "Recording",
    "Spikes",
    "Traces",
    "Series",
    "SOURCES",
    "ROLES",
    "DEFAULT_ROLE",
    "TRANSFORMS_TOPIC",
    "SENSORS",
    "CONTACTS",
    "SWITCHES",
    "joint_states_topic",
    "record_simulation",
    "read_mcap",
    "rrd_differences",
    "rrd_equal",
    "run_metadata",
    "config_hash",
    "start_time",
]
