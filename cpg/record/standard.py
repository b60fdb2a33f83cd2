"""The standard sensor and contact channels: one topic, schema name, field set and unit per concept for every body.

A physics run (source ``physics``) and a robot run (source ``hardware``, the RedBot or the
virtual RedBot behind ``cpg hw run --plant physics``) write their sensors and foot
contacts on the same MCAP topics, whatever the source, so a script or a Foxglove layout
made for one reads the other (docs/recordings.md, "The standard channels"):

- ``/sensors/switches``: table03's four switches, 0 open / 1 closed;
- ``/sensors/adc``: the potentiometers' 10-bit ADC counts, one per joint;
- ``/sensors/angles``: the joint angles as the controller decodes the counts (deg, RedBot
  conventions), the ``<joint>_angle`` inputs of a closed-loop controller;
- ``/contacts``: per foot, the normal and tangential contact force (N), where the source
  knows them (physics).

Foxglove publishes no schema for foot switches, ADC counts or contact forces (its
schemas cover geometry, images, logs and joint states), so each is a project JSON Schema
with its own name (`SCHEMAS`), flat fields that Foxglove's Plot panel plots directly.
"""

from __future__ import annotations

from cpg.robot import JOINTS

#: table03's switches, in the order of the protocol's switch bits and the controller's inputs
SWITCHES = ("left_foot", "right_foot", "left_shin", "right_shin")
#: concept -> (MCAP topic, schema name, channel kind, units, value type)
SENSORS = {
    "switches": ("/sensors/switches", "cpg.Switches", "switches", "1 closed, 0 open", "integer"),
    "adc_counts": ("/sensors/adc", "cpg.AdcCounts", "adc_counts", "counts (10-bit ADC, 0 .. 1023)", "integer"),
    "angles_deg": ("/sensors/angles", "cpg.SensorAngles", "sensor_angles",
                   "deg as decoded from the ADC counts (RedBot conventions: hip + forward, knee 180 = straight)", "number"),
}
CONTACTS = ("/contacts", "cpg.FootContacts", "contacts", "N (normal: the ground's push along its normal; tangential: "
            "the friction force's magnitude)", "number")
#: the fields each concept must name, in this order
SENSOR_FIELDS = {"switches": SWITCHES, "adc_counts": JOINTS, "angles_deg": JOINTS}
#: schema name of every standard JSON channel (topic -> name)
SCHEMAS = {topic: name for topic, name, *_ in (*SENSORS.values(), CONTACTS)}


def rerun_entity(source: str, topic: str) -> str:
    """The rerun entity of a standard topic: under the source, so two bodies' files can be opened together."""
    return f"{source}/foot_contacts" if topic == CONTACTS[0] else f"{source}{topic}"


def contact_fields(legs) -> list[str]:
    return [f"{leg}_{what}" for leg in legs for what in ("normal", "tangential")]
