"""Controller instances: one interface, several backends (Brian2's model / device split).

`make_instance(controller, backend, dtype)` returns an object (`cpg.sim.instance.InstanceBase`) with
    tick() -> TickOutput      one servo tick (steps_per_tick updates) and its commands, open loop
    run(n_ticks) -> Run       many ticks at once (the same arithmetic, fewer Python calls)
    reset()                   back to the controller's start-up state
    state() / restore(state)  a `ControllerState` to read, save and put back
    tick(sensors)             one tick with a sensor sample (input name -> value), heard `delay_ticks`
                              later through the controller's inputs (format version 2, cpg.model.inputs)
    i_ext                     (reference, numba) each neuron's external current, 0 unless set: the
                              input term of dv/dt (`cpg.sim.equations.input_current`), held over the ticks;
                              tick(sensors) sets it (the c backend keeps it in the generated C's state)
Backends: ``reference`` (plain Python, float64 or float32: the readable specification),
``numba`` (compiled, float64 or float32: what long runs use) and ``c`` (the generated firmware built
for the host, loaded with ctypes; registered by `cpg.firmware`). Every float64 backend
gives the same bits.
"""

from __future__ import annotations

from typing import Any, Callable

from cpg.errors import UserError

#: backend name -> factory(controller, dtype) -> instance. An engine adds its own with
#: `register_backend` when it is imported (this module: reference and numba, at its end;
#: `cpg.firmware`: c), so every backend is a real import that the layer contract sees.
BACKENDS: dict[str, Callable[[Any, str], Any]] = {}
#: the arithmetic each backend offers; "fixed" is the firmware's fixed point (docs/firmware.md)
BACKEND_DTYPES: dict[str, tuple[str, ...]] = {}
DTYPES = ("float64", "float32", "fixed")


def register_backend(name: str, factory: Callable[[Any, str], Any], dtypes: tuple[str, ...] = ("float64",)) -> None:
    """Make ``backend=name`` available; `factory(controller, dtype)` returns the instance."""
    unknown = [d for d in dtypes if d not in DTYPES]
    if unknown:
        raise ValueError(f"backend {name!r}: unknown dtype(s) {unknown}; choose from {DTYPES}")
    BACKENDS[name] = factory
    BACKEND_DTYPES[name] = tuple(dtypes)


def make_instance(controller, backend: str = "numba", dtype: str = "float64"):
    if backend not in BACKENDS:
        raise UserError(f"unknown backend {backend!r}; choose one of {', '.join(sorted(BACKENDS))}"
                        + ("" if "c" in BACKENDS else " (c, the generated firmware, once cpg.firmware is imported)"))
    if dtype not in BACKEND_DTYPES[backend]:
        raise UserError(f"backend {backend!r} has no dtype {dtype!r}; choose one of {', '.join(BACKEND_DTYPES[backend])}")
    return BACKENDS[backend](controller, dtype)


def _reference_instance(controller, dtype: str):
    from cpg.sim.reference import ReferenceInstance

    return ReferenceInstance(controller, dtype)


def _numba_instance(controller, dtype: str):
    from cpg.sim.stepper import NumbaInstance

    return NumbaInstance(controller, dtype)


register_backend("reference", _reference_instance, ("float64", "float32"))
register_backend("numba", _numba_instance, ("float64", "float32"))
