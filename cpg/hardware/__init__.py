"""Runs on the RedBot (or a virtual one) over the serial link: protocol, client, recording, comparison.

`protocol` (frames and messages, pure), `link` (a pyserial client with a reader thread),
`virtual` (the emulated robots), `session` (one recorded run), `calibrate`, `compare`,
`servo_model` (a Python servo model, the oracle for the virtual robot). See docs/hardware.md.
"""
