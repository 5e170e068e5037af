"""Closed-loop scenarios: ``musco run SCENARIO.toml [--out DIR] [--publish] [--connect ENDPOINT]``.

A scenario is a TOML file (read with :mod:`tomllib`); paths in it are relative
to the file. Every key is checked; an error names it (``controllers[1].kp``).

```toml
name = "inverted_pendulum_reflex"          # run id (default: the file's stem)
description = "..."

[model]
osim = "../models/X/x.osim"                # built into an FMU on the fly (cached), or
# fmu = "plant.fmu"                        # an FMU built by `musco fmu build`
outputs = "q,u,activation,fiber_length"    # output groups when building (default all)

[simulation]
duration = 2.0                             # [s]
step = 0.001                               # communication step [s]
t_start = 0.0
rollback = false

[parameters]                               # FMU parameters, e.g. accuracy, max_step
accuracy = 1e-6

[initial_state]                            # .osim models only: written into a copy of the
"theta" = { value = 0.0, speed = -2.0 }    # model (coordinate default value/speed) before
                                           # building; the FMU has no start-value inputs

[[controllers]]
type = "constant"                          # inputs held at values
values = { "excitation.left" = 0.05 }

[[controllers]]
type = "sto"                               # open loop: a .sto, linear interpolation,
file = "controls.sto"                      # ends held; columns named after inputs or
                                           # muscles (then excitation.<muscle>)

[[controllers]]
type = "pid"                               # on one output (q.<coord> or u.<coord>)
output = "q.theta"
setpoint = 0.0
kp = 50.0; ki = 0.0; kd = 5.0              # derivative_filter_time, output_min, output_max
input = "excitation.left"                  # onto one input, or
# muscles = ["left", "right"]              # a generalised force through a MuscleGainMatrix
                                           # (moment arms at the default pose; an FMU
                                           # scenario gives moment_arms = [...] itself)
# coordinate = "r_shoulder_elev"           # the force's coordinate (default the output's)
# feedforward = { left = 0.05, ... }       # excitations the PID's part is added to (clamped)
# add_outputs = { "q.x" = -0.1 }           # measured: output + Σ weight·other output

[[controllers]]
type = "stretch_reflex"
muscles = ["left", "right"]
kp = 8.0                                   # [1/m], a number or { left = ..., right = ... }
kd = 0.5                                   # [s/m]
delay = 0.025                              # [s], default 25 ms
feedforward = 0.05                         # e_ff
excitation_min = 0.01; excitation_max = 1.0

[[disturbances]]
type = "force_pulses"                      # on an input of the FMU (error if it has none)
input = "force.rod.x"
count = 3; amplitude = [-20.0, 20.0]; duration = 0.05; window = [0.5, 1.5]; seed = 1

[outputs]
variables = ["q.theta", ...]               # recorded outputs (default every output)
figures = true

[metrics]
coordinate = "theta"                       # the angle the metrics are about
plus = { "q.phi" = 1.0 }                   # optional: outputs added to it [rad], e.g. to measure in ground
target = 0.0                               # [deg]
tolerance = 1.0                            # [deg]: recovered when |θ − target| stays below
```

Stretch reflex sign: the gains here are positive for a stretch reflex (a fibre
lengthened beyond its reference, or lengthening, excites its muscle):
``e = e_ff + kp·(l_CE(t−Δ) − l_ref) + kd·v_CE(t−Δ)``, clamped; the reference
fibre lengths are those measured at the start. :class:`musco.control.StretchReflex`
writes the same law as ``kp'·(l_ref − l_CE) + kd'·(−v_CE)``, so it is given
``kp' = −kp`` and ``kd' = −kd``.

The results folder holds ``states.sto`` (outputs), ``controls.sto`` (inputs),
``meta.json``, ``events.json`` (what ``musco record`` writes, byte for byte),
``metrics.json``, ``figures/*.png`` and ``run.log``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import sys
import time as _time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import MuscoError

__all__ = ["Scenario", "ScenarioError", "ScenarioRun", "add_arguments", "load_scenario", "main", "run_scenario"]

CONTROLLER_TYPES = ("constant", "sto", "pid", "stretch_reflex")
DISTURBANCE_TYPES = ("force_pulses",)


class ScenarioError(MuscoError, ValueError):
    """An invalid scenario; the message names the file and the key."""


# --------------------------------------------------------------------------- validation helpers


class _Table:
    """A TOML table with its key path, for messages that name the key."""

    def __init__(self, data: Any, where: str, file: str) -> None:
        if not isinstance(data, dict):
            raise ScenarioError(f"{file}: {where or 'the file'}: must be a table")
        self.data = data
        self.where = where
        self.file = file
        self.used: set[str] = set()

    def key(self, k: str) -> str:
        return f"{self.where}.{k}" if self.where else k

    def fail(self, k: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.file}: {self.key(k)}: {msg}")

    def has(self, k: str) -> bool:
        return k in self.data

    def raw(self, k: str, default: Any = None) -> Any:
        self.used.add(k)
        return self.data.get(k, default)

    def number(self, k: str, default: float | None = None, *, positive: bool = False,
               non_negative: bool = False) -> float:
        v = self.raw(k)
        if v is None:
            if default is None:
                raise self.fail(k, "missing (a number)")
            return default
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(k, f"must be a finite number, got {v!r}")
        if positive and not v > 0:
            raise self.fail(k, f"must be positive, got {v!r}")
        if non_negative and v < 0:
            raise self.fail(k, f"must not be negative, got {v!r}")
        return float(v)

    def integer(self, k: str, default: int) -> int:
        v = self.raw(k, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(k, f"must be a whole number, got {v!r}")
        return v

    def string(self, k: str, default: str | None = None) -> str:
        v = self.raw(k, default)
        if v is None:
            raise self.fail(k, "missing (a string)")
        if not isinstance(v, str) or not v:
            raise self.fail(k, f"must be a non-empty string, got {v!r}")
        return v

    def boolean(self, k: str, default: bool) -> bool:
        v = self.raw(k, default)
        if not isinstance(v, bool):
            raise self.fail(k, f"must be true or false, got {v!r}")
        return v

    def strings(self, k: str, default: list[str] | None = None) -> list[str]:
        v = self.raw(k, default)
        if v is None:
            raise self.fail(k, "missing (a list of strings)")
        if not isinstance(v, list) or not v or not all(isinstance(s, str) and s for s in v):
            raise self.fail(k, f"must be a non-empty list of strings, got {v!r}")
        if len(set(v)) != len(v):
            raise self.fail(k, f"has duplicates: {v!r}")
        return list(v)

    def pair(self, k: str, default: tuple[float, float] | None = None) -> tuple[float, float]:
        v = self.raw(k)
        if v is None:
            if default is None:
                raise self.fail(k, "missing ([low, high])")
            return default
        if (not isinstance(v, list) or len(v) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
                or not v[0] <= v[1]):
            raise self.fail(k, f"must be [low, high] with low <= high, got {v!r}")
        return float(v[0]), float(v[1])

    def per_item(self, k: str, items: Sequence[str], default: float | None = None) -> np.ndarray:
        """A number for all ``items`` or a table ``{item = number}`` naming each."""
        v = self.raw(k)
        if v is None:
            if default is None:
                raise self.fail(k, f"missing (a number, or a table with a number for each of {list(items)})")
            return np.full(len(items), float(default))
        if isinstance(v, dict):
            unknown = sorted(set(v) - set(items))
            missing = [m for m in items if m not in v]
            if unknown:
                raise self.fail(k, f"names {unknown}, not among {list(items)}")
            if missing and default is None:
                raise self.fail(k, f"has no value for {missing}")
            out = []
            for m in items:
                x = v.get(m, default)
                if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                    raise self.fail(f"{k}.{m}", f"must be a finite number, got {x!r}")
                out.append(float(x))
            return np.asarray(out)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(k, f"must be a finite number or a table of numbers per item, got {v!r}")
        return np.full(len(items), float(v))

    def table(self, k: str, default: dict[str, Any] | None = None) -> _Table:
        v = self.raw(k, {} if default is None else default)
        return _Table(v, self.key(k), self.file)

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise self.fail(unknown[0], f"unknown key (known here: {', '.join(sorted(self.used)) or 'none'})")


# --------------------------------------------------------------------------- scenario


@dataclass
class Scenario:
    """A validated scenario (see the module docstring for the file format)."""

    path: Path
    name: str
    description: str
    osim: Path | None
    fmu: Path | None
    fmu_outputs: str | None
    duration: float
    step: float
    t_start: float
    rollback: bool
    parameters: dict[str, float]
    initial_state: dict[str, dict[str, float]]
    controllers: list[_Table]
    disturbances: list[_Table]
    output_variables: list[str] | None
    figures: bool
    metric_coordinate: str | None
    metric_target_deg: float
    metric_tolerance_deg: float
    raw: dict[str, Any] = field(default_factory=dict)
    #: outputs added (with weights) to the metric coordinate, e.g. the joint
    #: angles that carry a pinned body, to measure its angle in ground
    metric_plus: dict[str, float] = field(default_factory=dict)


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Reads and checks a scenario file (types and keys; names against the FMU at run time)."""
    p = Path(path)
    file = str(p)
    if not p.is_file():
        raise ScenarioError(f"scenario {file}: no such file")
    try:
        with p.open("rb") as f:
            raw = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{file}: not valid TOML: {e}") from None
    top = _Table(raw, "", file)
    base = p.resolve().parent
    name = top.string("name", p.stem)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise top.fail("name", f"must be letters, digits, '_', '-' or '.', got {name!r}")
    description = top.raw("description", "")
    if not isinstance(description, str):
        raise top.fail("description", "must be a string")

    model = top.table("model")
    if model.has("osim") == model.has("fmu"):
        raise model.fail("osim", "give exactly one of model.osim and model.fmu")
    osim = fmu = None
    if model.has("osim"):
        osim = (base / model.string("osim")).resolve()
        if not osim.is_file():
            raise model.fail("osim", f"{osim}: no such file")
    else:
        fmu = (base / model.string("fmu")).resolve()
        if not fmu.is_file():
            raise model.fail("fmu", f"{fmu}: no such file")
    fmu_outputs = model.raw("outputs")
    if fmu_outputs is not None and (not isinstance(fmu_outputs, str) or osim is None):
        raise model.fail("outputs", "must be a comma-separated string of output groups, and only with model.osim")
    model.done()

    sim = top.table("simulation")
    duration = sim.number("duration", positive=True)
    step = sim.number("step", 1e-3, positive=True)
    t_start = sim.number("t_start", 0.0)
    rollback = sim.boolean("rollback", False)
    n = round(duration / step)
    if n < 1 or abs(n * step - duration) > 1e-9 * max(1.0, duration):
        raise sim.fail("duration", f"{duration} s is not a whole number of steps of {step} s")
    sim.done()

    params_t = top.table("parameters")
    parameters = {k: params_t.number(k) for k in list(params_t.data)}
    params_t.done()

    init_t = top.table("initial_state")
    initial_state: dict[str, dict[str, float]] = {}
    for coord in list(init_t.data):
        c = init_t.table(coord)
        entry = {}
        if c.has("value"):
            entry["value"] = c.number("value")
        if c.has("speed"):
            entry["speed"] = c.number("speed")
        c.done()
        if not entry:
            raise init_t.fail(coord, "give value and/or speed")
        initial_state[coord] = entry
    init_t.done()
    if initial_state and osim is None:
        raise init_t.fail(next(iter(initial_state)),
                          "an FMU has no start-value inputs for coordinates (fmu/README.md, Limits): "
                          "use model.osim, or set the coordinate's default_value/default_speed_value in the model")

    def tables(key: str, kinds: Sequence[str]) -> list[_Table]:
        v = top.raw(key, [])
        if not isinstance(v, list):
            raise top.fail(key, f"must be an array of tables ([[{key}]])")
        out = []
        for i, item in enumerate(v):
            t = _Table(item, f"{key}[{i}]", file)
            kind = t.string("type")
            if kind not in kinds:
                raise t.fail("type", f"unknown type {kind!r} (one of {', '.join(kinds)})")
            out.append(t)
        return out

    controllers = tables("controllers", CONTROLLER_TYPES)
    disturbances = tables("disturbances", DISTURBANCE_TYPES)

    outs = top.table("outputs")
    variables = outs.strings("variables") if outs.has("variables") else None
    figures = outs.boolean("figures", True)
    outs.done()

    met = top.table("metrics")
    coordinate = met.string("coordinate") if met.has("coordinate") else None
    target = met.number("target", 0.0)
    tolerance = met.number("tolerance", 1.0, positive=True)
    plus: dict[str, float] = {}
    if met.has("plus"):
        pt = met.table("plus")
        for k in list(pt.data):
            plus[k] = pt.number(k)
        pt.done()
    met.done()
    top.done()
    return Scenario(p, name, description, osim, fmu, fmu_outputs, duration, step, t_start, rollback, parameters,
                    initial_state, controllers, disturbances, variables, figures, coordinate, target, tolerance, raw,
                    metric_plus=plus)


# --------------------------------------------------------------------------- model → FMU (cached)


def cache_dir() -> Path:
    """Where built FMUs are kept: ``$MUSCO_CACHE_DIR``, else ``$XDG_CACHE_HOME/musco`` (``~/.cache/musco``)."""
    env = os.environ.get("MUSCO_CACHE_DIR")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "musco"


def _with_initial_state(text: str, initial: Mapping[str, Mapping[str, float]], fail: Callable[[str, str], Exception]) -> str:
    for coord, entry in initial.items():
        m = re.search(r'<Coordinate\s+name="' + re.escape(coord) + r'"\s*>(.*?)</Coordinate>', text, re.S)
        if m is None:
            raise fail(coord, "no coordinate of that name in the model")
        block = m.group(1)
        for key, tag in (("value", "default_value"), ("speed", "default_speed_value")):
            if key not in entry:
                continue
            new = f"<{tag}>{entry[key]!r}</{tag}>"
            block, k = re.subn(rf"<{tag}>[^<]*</{tag}>", new, block)
            if k == 0:
                block = new + block
        text = text[: m.start(1)] + block + text[m.end(1):]
    return text


def scenario_fmu(sc: Scenario, log: Callable[[str], None] = lambda s: None) -> Path:
    """The scenario's FMU: given, or built from the ``.osim`` (with the initial state) into the cache."""
    if sc.fmu is not None:
        return sc.fmu
    from .fmu import build_fmu, fmu_library

    assert sc.osim is not None
    text = sc.osim.read_text(encoding="utf-8")
    if sc.initial_state:
        text = _with_initial_state(text, sc.initial_state,
                                   lambda c, msg: ScenarioError(f"{sc.path}: initial_state.{c}: {msg}"))
    lib = fmu_library()
    h = hashlib.sha256()
    for part in (text.encode(), (sc.fmu_outputs or "").encode(), lib.read_bytes()):
        h.update(hashlib.sha256(part).digest())
    key = h.hexdigest()[:20]
    folder = cache_dir() / "fmu"
    fmu = folder / f"{sc.osim.stem}-{key}.fmu"
    if fmu.is_file():
        log(f"FMU {fmu} (cached)")
        return fmu
    folder.mkdir(parents=True, exist_ok=True)
    model = sc.osim
    if sc.initial_state:
        model = folder / f"{key}" / sc.osim.name
        model.parent.mkdir(parents=True, exist_ok=True)
        model.write_text(text, encoding="utf-8", newline="\n")
    t0 = _time.perf_counter()
    build_fmu(model, fmu, outputs=sc.fmu_outputs)
    log(f"FMU {fmu} built from {model} in {_time.perf_counter() - t0:.2f} s")
    return fmu


# --------------------------------------------------------------------------- controllers


def _excitation(name: str, inputs: Sequence[str]) -> str:
    return name if name in inputs else f"excitation.{name}"


class _Constant:
    def __init__(self, names: list[str], values: np.ndarray) -> None:
        self.outputs: list[str] = []
        self.inputs = names
        self.values = values

    def __call__(self, t: float, y: np.ndarray, u: np.ndarray) -> None:
        u[:] = self.values


class _StoControls:
    def __init__(self, names: list[str], time: np.ndarray, table: np.ndarray) -> None:
        self.outputs: list[str] = []
        self.inputs = names
        self.time = time
        self.table = table  # (n, len(names))

    def __call__(self, t: float, y: np.ndarray, u: np.ndarray) -> None:
        for j in range(len(self.inputs)):
            u[j] = np.interp(t, self.time, self.table[:, j])


class _PidController:
    def __init__(self, pid: Any, output: str, setpoint: float, inputs: list[str], step: float,
                 gains: Any = None, lo: float = -math.inf, hi: float = math.inf,
                 feedforward: np.ndarray | None = None, e_lo: np.ndarray | None = None,
                 e_hi: np.ndarray | None = None, add_outputs: Mapping[str, float] | None = None) -> None:
        self.pid = pid
        # the measurement: the output plus weighted other outputs (e.g. a pole angle plus the hand's position)
        self.weights = np.asarray(list(add_outputs.values()), float) if add_outputs else None
        self.feedforward = feedforward
        if feedforward is not None:  # e = clamp(e_ff + G⁺·max(τ, 0) + G⁻·min(τ, 0))
            self._gp = np.asarray(gains.gains_positive)[:, 0].copy()
            self._gn = np.asarray(gains.gains_negative)[:, 0].copy()
            self._e_lo, self._e_hi = e_lo, e_hi
        self.outputs = [output, *(add_outputs or {})]
        self.inputs = inputs
        self.setpoint = setpoint
        self.step = step
        self.gains = gains
        self.lo, self.hi = lo, hi
        self._tau = np.zeros(1)

    def __call__(self, t: float, y: np.ndarray, u: np.ndarray) -> None:
        meas = float(y[0]) if self.weights is None else float(y[0] + self.weights @ y[1:])
        v = self.pid.step(self.step, self.setpoint, meas)
        if self.gains is None:
            u[0] = min(max(v, self.lo), self.hi)
        elif self.feedforward is not None:
            u[:] = np.clip(self.feedforward + (self._gp if v > 0 else self._gn) * v, self._e_lo, self._e_hi)
        else:
            self._tau[0] = v
            u[:] = self.gains.apply(self._tau)


class _Reflex:
    """Stretch reflex on fibre lengths and velocities (reference: the lengths at the start)."""

    def __init__(self, reflex: Any, muscles: list[str], inputs: list[str], e_ff: np.ndarray) -> None:
        nm = len(muscles)
        self.reflex = reflex
        self.muscles = muscles
        self.outputs = [f"fiber_length.{m}" for m in muscles] + [f"fiber_velocity.{m}" for m in muscles]
        self.inputs = inputs
        self.e_ff = e_ff
        self.nm = nm
        self.l_ref: np.ndarray | None = None

    def __call__(self, t: float, y: np.ndarray, u: np.ndarray) -> None:
        nm = self.nm
        l_ce = np.ascontiguousarray(y[:nm])
        v_ce = np.ascontiguousarray(y[nm:])
        if self.l_ref is None:
            self.l_ref = l_ce.copy()
            self.reflex.prime(l_ce, v_ce)
        u[:] = self.reflex.step(self.e_ff, self.l_ref, l_ce, v_ce)


class _Tap:
    """Reads every recorded output each step: live publishing and progress
    (the master's own work: timed with the master, not the controllers)."""

    master_side = True

    def __init__(self, outputs: list[str], n_steps: int, t_start: float, step: float,
                 publisher: Any, say: Callable[[str], None], progress_every: float = 2.0) -> None:
        self.outputs = outputs
        self.inputs: list[str] = []
        self.publisher = publisher
        self.n = n_steps
        self.t_start, self.step = t_start, step
        self.say = say
        self.every = progress_every
        self._next = _time.monotonic() + progress_every
        self._t0 = _time.monotonic()

    def __call__(self, t: float, y: np.ndarray, u: np.ndarray) -> None:
        if self.publisher is not None:
            self.publisher.append(t, y)
        now = _time.monotonic()
        if now >= self._next:
            k = int(round((t - self.t_start) / self.step))
            self.say(f"t = {t:.4g} s, step {k}/{self.n} ({100 * k / max(self.n, 1):.0f} %), "
                     f"{now - self._t0:.1f} s wall")
            self._next = now + self.every


def _muscle_list(t: _Table, key: str, fmu_inputs: Sequence[str], fmu_outputs: Sequence[str],
                 need_outputs: Sequence[str] = ()) -> list[str]:
    muscles = t.strings(key)
    for m in muscles:
        if f"excitation.{m}" not in fmu_inputs:
            raise t.fail(key, f"the FMU has no input 'excitation.{m}' (muscles: "
                              f"{', '.join(i[len('excitation.'):] for i in fmu_inputs if i.startswith('excitation.'))})")
        for g in need_outputs:
            if f"{g}.{m}" not in fmu_outputs:
                raise t.fail(key, f"the FMU has no output '{g}.{m}' (build it with the '{g}' output group)")
    return muscles


def _bounds(md: Any) -> dict[str, tuple[float, float]]:
    """[min, max] of each input from the model description (−inf/inf where not given)."""
    out = {}
    for v in md.modelVariables:
        if v.causality == "input":
            lo = float(v.min) if getattr(v, "min", None) is not None else -math.inf
            hi = float(v.max) if getattr(v, "max", None) is not None else math.inf
            out[v.name] = (lo, hi)
    return out


def _make_controller(t: _Table, sc: Scenario, fmu_inputs: list[str], fmu_outputs: list[str],
                     bounds: Mapping[str, tuple[float, float]]) -> Any:
    from . import control

    kind = t.raw("type")
    if kind == "constant":
        vt = t.table("values")
        names, values = [], []
        for k in list(vt.data):
            name = _excitation(k, fmu_inputs)
            if name not in fmu_inputs:
                raise vt.fail(k, f"the FMU has no input {name!r}")
            names.append(name)
            values.append(vt.number(k))
        vt.done()
        if not names:
            raise t.fail("values", "empty: give { input = value, ... }")
        t.done()
        return _Constant(names, np.asarray(values))
    if kind == "sto":
        from .io.sto import read_sto

        f = (sc.path.resolve().parent / t.string("file")).resolve()
        if not f.is_file():
            raise t.fail("file", f"{f}: no such file")
        table = read_sto(f)
        labels = [c for c in table.labels if c != "time"]
        names = []
        for c in labels:
            name = _excitation(c, fmu_inputs)
            if name not in fmu_inputs:
                raise t.fail("file", f"{f}: column {c!r} is not an input of the FMU")
            names.append(name)
        if not names or table.n_rows < 1:
            raise t.fail("file", f"{f}: no control columns or rows")
        t.done()
        return _StoControls(names, np.asarray(table["time"], float), np.column_stack([table[c] for c in labels]))
    if kind == "pid":
        output = t.string("output")
        if output not in fmu_outputs:
            raise t.fail("output", f"the FMU has no output {output!r}")
        setpoint = t.number("setpoint", 0.0)
        lo = t.number("output_min", -math.inf) if t.has("output_min") else -math.inf
        hi = t.number("output_max", math.inf) if t.has("output_max") else math.inf
        pid = control.Pid(kp=t.number("kp", 1.0), ki=t.number("ki", 0.0), kd=t.number("kd", 0.0),
                          derivative_filter_time=t.number("derivative_filter_time", 0.0, non_negative=True),
                          output_min=lo, output_max=hi)
        add_outputs: dict[str, float] = {}
        if t.has("add_outputs"):
            at = t.table("add_outputs")
            for k in list(at.data):
                if k not in fmu_outputs or k == output:
                    raise at.fail(k, f"the FMU has no output {k!r} (or it is the PID's output)")
                add_outputs[k] = at.number(k)
            at.done()
        if t.has("input") == t.has("muscles"):
            raise t.fail("input", "give exactly one of input (one FMU input) and muscles (through a muscle gain matrix)")
        if t.has("input"):
            inp = t.string("input")
            if inp not in fmu_inputs:
                raise t.fail("input", f"the FMU has no input {inp!r}")
            t.done()
            return _PidController(pid, output, setpoint, [inp], sc.step, None, lo, hi, add_outputs=add_outputs)
        muscles = _muscle_list(t, "muscles", fmu_inputs, fmu_outputs)
        coord = t.string("coordinate") if t.has("coordinate") else output.split(".", 1)[1]
        if t.has("moment_arms"):
            r = t.per_item("moment_arms", muscles)
            f0 = t.per_item("max_isometric_force", muscles)
        else:
            if sc.osim is None:
                raise t.fail("moment_arms", "needed with model.fmu (moment arm of each muscle about the coordinate [m])")
            from .model import Model

            m = Model.from_osim(sc.osim)
            if coord not in m.coordinate_names:
                raise t.fail("coordinate" if t.has("coordinate") else "output",
                             f"{coord!r} is not a coordinate of the model")
            r = np.asarray([m.moment_arm(mu, coord) for mu in muscles])
            f0 = (t.per_item("max_isometric_force", muscles) if t.has("max_isometric_force")
                  else _max_isometric_forces(sc.osim, muscles, t))
        lo_e = np.asarray([max(bounds[f"excitation.{m}"][0], 0.0) for m in muscles])
        hi_e = np.asarray([min(bounds[f"excitation.{m}"][1], 1.0) for m in muscles])
        gains = control.MuscleGainMatrix(r.reshape(1, -1), f0, excitation_min=lo_e, excitation_max=hi_e)
        e_ff = t.per_item("feedforward", muscles) if t.has("feedforward") else None
        t.done()
        return _PidController(pid, output, setpoint, [f"excitation.{m}" for m in muscles], sc.step, gains,
                              feedforward=e_ff, e_lo=lo_e, e_hi=hi_e, add_outputs=add_outputs)
    # stretch_reflex
    muscles = _muscle_list(t, "muscles", fmu_inputs, fmu_outputs, ("fiber_length", "fiber_velocity"))
    kp = t.per_item("kp", muscles)
    kd = t.per_item("kd", muscles, default=0.0)
    e_ff = t.per_item("feedforward", muscles, default=0.0)
    e_min = t.per_item("excitation_min", muscles, default=0.0)
    e_max = t.per_item("excitation_max", muscles, default=1.0)
    if not t.has("excitation_min"):  # the muscles' own lowest control (the FMU's input range)
        e_min = np.maximum(e_min, [bounds[f"excitation.{m}"][0] for m in muscles])
    if not t.has("excitation_max"):
        e_max = np.minimum(e_max, [bounds[f"excitation.{m}"][1] for m in muscles])
    delay = t.number("delay", 0.025, non_negative=True)
    try:
        reflex = control.StretchReflex(len(muscles), sc.step, -kp, -kd, np.zeros(len(muscles)),
                                       excitation_min=e_min, excitation_max=e_max, delay=delay)
    except control.ControlError as e:
        arg = getattr(e, "argument", None) or "delay"
        raise t.fail({"tendon_length": "muscles"}.get(arg, arg), str(e)) from None
    t.done()
    return _Reflex(reflex, muscles, [f"excitation.{m}" for m in muscles], e_ff)


def _max_isometric_forces(osim: Path, muscles: Sequence[str], t: _Table) -> np.ndarray:
    text = osim.read_text(encoding="utf-8")
    forces = []
    for mu in muscles:
        m = re.search(r'name="' + re.escape(mu) + r'"\s*>.*?<max_isometric_force>([^<]+)</max_isometric_force>', text, re.S)
        if m is None:
            raise t.fail("max_isometric_force", f"not found for muscle {mu!r} in {osim}: give it")
        forces.append(float(m.group(1)))
    return np.asarray(forces)


class _ForcePulses:
    """Rectangular pulses on one input, times and amplitudes drawn from a seeded generator."""

    def __init__(self, name: str, starts: np.ndarray, amplitudes: np.ndarray, duration: float) -> None:
        self.name = name
        self.starts = starts
        self.amplitudes = amplitudes
        self.duration = duration
        self._zero = {name: 0.0}

    def __call__(self, t: float) -> Mapping[str, float]:
        v = 0.0
        for s, a in zip(self.starts, self.amplitudes):
            if s <= t < s + self.duration:
                v += a
        return {self.name: v} if v else self._zero


def _make_disturbance(t: _Table, sc: Scenario, fmu_inputs: list[str]) -> _ForcePulses:
    name = t.string("input")
    count = t.integer("count", 1)
    amp = t.pair("amplitude")
    duration = t.number("duration", 0.05, positive=True)
    window = t.pair("window", (sc.t_start, sc.t_start + sc.duration))
    seed = t.integer("seed", 0)
    t.done()
    if count < 1:
        raise t.fail("count", f"must be at least 1, got {count}")
    if name not in fmu_inputs:
        forces = [i for i in fmu_inputs if i.startswith("force.")]
        raise t.fail("input", f"the FMU has no input {name!r}"
                     + (f" (its body forces: {', '.join(forces)})" if forces
                        else " (this FMU has no force.<body> inputs: it was built without them)"))
    rng = np.random.default_rng(seed)
    starts = np.sort(rng.uniform(window[0], window[1], count))
    amplitudes = rng.uniform(amp[0], amp[1], count)
    return _ForcePulses(name, starts, amplitudes, duration)


# --------------------------------------------------------------------------- metrics, figures


def metric_series(sc: Scenario, result: Any) -> tuple[str, str, np.ndarray] | None:
    """(coordinate, label, angle [deg] over time) the metrics are about:
    ``q.<coordinate>`` plus the weighted ``metrics.plus`` outputs (the label
    names them all); None without such an output."""
    coord = sc.metric_coordinate
    if coord is None:
        qs = [n for n in result.output_names if n.startswith("q.")]
        coord = qs[0][2:] if qs else None
    if coord is None or f"q.{coord}" not in result.output_names or not len(result.time):
        return None
    label = " + ".join([coord, *(n[2:] if n.startswith("q.") else n for n in sc.metric_plus)])
    return coord, label, np.degrees(result[f"q.{coord}"] + sum((w * result[n] for n, w in sc.metric_plus.items()), 0.0))


def compute_metrics(sc: Scenario, result: Any, series: tuple[str, str, np.ndarray] | None = None) -> dict[str, Any]:
    """The run's metrics; ``series`` is :func:`metric_series`'s result if already computed."""
    m: dict[str, Any] = {
        "scenario": sc.name,
        "completed": result.completed,
        "error": result.error,
        "t_end": float(result.time[-1]) if len(result.time) else None,
        "steps": max(len(result.time) - 1, 0),
        "communication_step_s": sc.step,
        "wall_time_s": result.wall_time,
        "plant_time_s": result.plant_time,
        "master_time_per_step_s": result.master_time_per_step,
        "controller_time_per_step_s": result.controller_time_per_step,
        "fmu_init_time_s": result.init_time,
        "steps_retried": result.steps_retried,
    }
    if series is None:
        series = metric_series(sc, result)
    if series is not None:
        coord, _, theta = series
        err = theta - sc.metric_target_deg
        a = np.abs(err)
        outside = np.nonzero(a >= sc.metric_tolerance_deg)[0]
        if len(outside) == 0:
            t_rec: float | None = float(result.time[0] - sc.t_start)
        elif outside[-1] + 1 < len(a):
            t_rec = float(result.time[outside[-1] + 1] - sc.t_start)
        else:
            t_rec = None
        m.update({
            "coordinate": coord,
            "plus": dict(sc.metric_plus),
            "target_deg": sc.metric_target_deg,
            "tolerance_deg": sc.metric_tolerance_deg,
            "max_abs_error_deg": float(a.max()),
            "time_of_max_abs_error_s": float(result.time[int(a.argmax())]),
            "rms_error_deg": float(np.sqrt(np.mean(err**2))),
            "final_error_deg": float(err[-1]),
            "recovered": t_rec is not None,
            "time_to_recover_s": t_rec,
        })
    return m


def write_figures(folder: Path, result: Any, metric: tuple[str, np.ndarray, float, float] | None = None) -> list[Path]:
    """angle.png (with ``metric`` = (label, angle [deg], target, tolerance): a
    panel of the metric's angle against its target and tolerance band above
    the coordinates), activations.png, fiber_lengths.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    t = result.time
    groups = [
        ("angle", "q.", "angle [deg]", np.degrees),
        ("activations", "activation.", "activation [-]", None),
        ("fiber_lengths", "fiber_length.", "fibre length [m]", None),
    ]
    files = []
    for fname, prefix, ylabel, conv in groups:
        cols = [n for n in result.output_names if n.startswith(prefix)]
        if fname == "angle" and metric is not None:
            fig, (top, ax) = plt.subplots(2, 1, figsize=(7, 6), dpi=100, sharex=True, height_ratios=(1, 1.4))
            label, theta, target, tol = metric
            top.axhspan(target - tol, target + tol, color="tab:green", alpha=0.15, label=f"±{tol:g}°")
            top.axhline(target, color="tab:green", lw=0.8)
            top.plot(t, theta, color="k", lw=1.2, label=label)
            top.set_ylabel("metric [deg]")
            top.legend(loc="best", fontsize="small")
            top.grid(True, alpha=0.3)
        else:
            fig, ax = plt.subplots(figsize=(7, 3.5), dpi=100)
        for c in cols:
            y = result[c]
            ax.plot(t, conv(y) if conv is not None else y, label=c[len(prefix):])
        if cols:
            ax.legend(loc="best", fontsize="small")
        else:
            ax.text(0.5, 0.5, f"no {prefix}* outputs", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        path = folder / f"{fname}.png"
        fig.savefig(path)
        plt.close(fig)
        files.append(path)
    return files


# --------------------------------------------------------------------------- run


@dataclass
class ScenarioRun:
    """What :func:`run_scenario` did: the folder, the co-simulation result, the metrics."""

    out_dir: Path
    result: Any
    metrics: dict[str, Any]
    recorder_reports: list[dict[str, Any]]


def _units(md: Any, names: Sequence[str]) -> dict[str, str]:
    by_name = {v.name: v for v in md.modelVariables}
    units = {}
    for n in names:
        v = by_name.get(n)
        u = getattr(v, "unit", None) or getattr(getattr(v, "declaredType", None), "unit", None)
        if u:
            units[n] = str(u)
    return units


def run_scenario(path: str | os.PathLike[str], out: str | os.PathLike[str] | None = None, *,
                 publish: bool = False, connect: Sequence[str] = (), run_id: str | None = None,
                 wait_for_subscriber: float | None = None, say: Callable[[str], None] = print,
                 progress_every: float = 2.0) -> ScenarioRun:
    """Runs a scenario; writes the results folder (default ``out/<name>``); returns what it did.

    ``say`` gets each log line (also written to ``run.log``); a progress line comes every
    ``progress_every`` seconds of wall time while the co-simulation runs."""
    from .cosim import CoSimulation
    from .publish import make_event, run_meta, write_run_folder

    sc = load_scenario(path)
    out_dir = Path(out) if out is not None else Path("out") / sc.name
    out_dir.mkdir(parents=True, exist_ok=True)
    log_lines: list[str] = []

    def log(line: str) -> None:
        log_lines.append(line)
        say(line)

    log(f"scenario {sc.path} ({sc.name}): {sc.duration:g} s at {sc.step:g} s steps")
    fmu = scenario_fmu(sc, log)
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    fmu_inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    fmu_outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    fmu_params = {v.name for v in md.modelVariables if v.causality == "parameter"}
    for k in sc.parameters:
        if k not in fmu_params:
            raise ScenarioError(f"{sc.path}: parameters.{k}: not a parameter of the FMU ({', '.join(sorted(fmu_params))})")
    if sc.output_variables is not None:
        for v in sc.output_variables:
            if v not in fmu_outputs:
                raise ScenarioError(f"{sc.path}: outputs.variables: the FMU has no output {v!r}")
    for v in sc.metric_plus:
        if v not in fmu_outputs:
            raise ScenarioError(f"{sc.path}: metrics.plus.{v}: the FMU has no output {v!r}")
    bounds = _bounds(md)
    controllers = [_make_controller(t, sc, fmu_inputs, fmu_outputs, bounds) for t in sc.controllers]
    disturbances = [_make_disturbance(t, sc, fmu_inputs) for t in sc.disturbances]
    recorded = list(sc.output_variables) if sc.output_variables is not None else list(fmu_outputs)
    for n in [*(n for c in controllers for n in c.outputs), *sc.metric_plus]:  # read even if not asked for
        if n not in recorded:
            recorded.append(n)
    n_steps = int(round(sc.duration / sc.step))
    rid = run_id or sc.name
    units = _units(md, recorded)
    model_desc = str(sc.osim or sc.fmu)
    scenario_doc = json.loads(json.dumps(sc.raw, default=str))
    for c in controllers:
        log(f"controller {type(c).__name__.lstrip('_')}: inputs {', '.join(c.inputs)}")
    for d in disturbances:
        log(f"disturbance on {d.name}: pulses at {', '.join(f'{s:.3f}' for s in d.starts)} s, "
            f"amplitudes {', '.join(f'{a:.3g}' for a in d.amplitudes)}, {d.duration:g} s each")

    publisher = None
    if publish:
        from .publish import RunPublisher

        wait = wait_for_subscriber if wait_for_subscriber is not None else (10.0 if connect else 1.0)
        publisher = RunPublisher(rid, recorded, units=units, model=model_desc, scenario=scenario_doc,
                                 t_start=sc.t_start, connect=list(connect), wait_for_subscriber=wait)
        publisher.open()
        log(f"publishing musco/run/{rid}/** (listening on {','.join(publisher.listen_endpoints) or 'config'}; "
            f"subscriber {'present' if publisher.has_subscribers else 'not yet seen'})")
    tap = _Tap(recorded, n_steps, sc.t_start, sc.step, publisher, log, progress_every)
    written = {n for c in controllers for n in c.inputs}
    by_name = {v.name: v for v in md.modelVariables}
    start_values = {}
    for d in disturbances:  # an input only disturbed starts at the FMU's start value (0 clamped to its range)
        if d.name not in written:
            v = by_name[d.name]
            lo, hi = bounds[d.name]
            start_values[d.name] = float(v.start) if v.start is not None else min(max(0.0, lo), hi)
    try:
        with CoSimulation(fmu, step=sc.step, outputs=recorded, parameters=sc.parameters, start_values=start_values,
                          controllers=[tap, *controllers], disturbances=disturbances, rollback=sc.rollback,
                          logger=log) as cs:
            result = cs.run(sc.t_start + n_steps * sc.step, t_start=sc.t_start)
        series = metric_series(sc, result)
        metrics = compute_metrics(sc, result, series)
        if publisher is not None:
            if result.error is not None:
                publisher.error(float(result.time[-1]) if len(result.time) else None, result.error)
            publisher.end()
            publisher.close()
            meta, events = publisher.meta, publisher.events
        else:
            meta = run_meta(rid, recorded, units=units, model=model_desc, scenario=scenario_doc)
            t_last = float(result.time[-1]) if len(result.time) else sc.t_start
            events = [make_event("start", sc.t_start)]
            if result.error is not None:
                events.append(make_event("error", t_last, result.error))
            events.append(make_event("end", t_last))
    except BaseException:
        if publisher is not None:
            publisher.__exit__(*sys.exc_info())
        raise
    reports = list(publisher.recorder_reports) if publisher is not None else []
    write_run_folder(out_dir, meta, result.time, result.output_names, result.outputs, events)
    from .io.sto import write_sto

    if result.input_names:
        write_sto(out_dir / "controls.sto", result.time, result.input_names, result.inputs, name=f"{rid}_controls")
    else:
        write_sto(out_dir / "controls.sto", result.time, [], np.zeros((len(result.time), 0)), name=f"{rid}_controls")
    if publisher is not None:
        metrics["published"] = {"rows": publisher.rows_published, "messages": publisher.messages_published,
                                "recorders": reports}
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True, allow_nan=False) + "\n",
                                          encoding="utf-8")
    if sc.figures and len(result.time):
        files = write_figures(out_dir / "figures", result,
                              None if series is None else (series[1], series[2], sc.metric_target_deg, sc.metric_tolerance_deg))
        log(f"figures: {', '.join(str(f) for f in files)}")
    if result.error is not None:
        log(f"run stopped at t = {metrics['t_end']}: {result.error}")
    summary = (f"{out_dir}: {metrics['steps']} steps, master {1e6 * result.master_time_per_step:.1f} µs/step "
               f"(controllers {1e6 * result.controller_time_per_step:.1f} µs/step)")
    if series is not None:
        rec = metrics["time_to_recover_s"]
        summary += (f", max |{series[1]} − target| {metrics['max_abs_error_deg']:.3g}°, "
                    f"RMS {metrics['rms_error_deg']:.3g}°, "
                    + (f"recovered (|err| < {sc.metric_tolerance_deg:g}° from then on) after {rec:.3f} s"
                       if rec is not None else "not recovered"))
    log(summary)
    (out_dir / "run.log").write_text("\n".join(log_lines) + "\n", encoding="utf-8")
    return ScenarioRun(out_dir, result, metrics, reports)


# --------------------------------------------------------------------------- command line


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``musco run`` options."""
    p.add_argument("scenario", metavar="SCENARIO.toml", help="scenario file")
    p.add_argument("--out", metavar="DIR", help="results folder (default out/<scenario name>)")
    p.add_argument("--publish", action="store_true", help="publish the run live over zenoh (musco/run/<id>/...)")
    p.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                   help="zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable; with --publish)")
    p.add_argument("--run-id", metavar="ID", help="run id (default: the scenario's name)")


def main(args: argparse.Namespace) -> int:
    """Run ``musco run``: 0 when the run completed, 1 when it stopped early."""
    if args.connect and not args.publish:
        raise ScenarioError("--connect needs --publish")
    run = run_scenario(args.scenario, args.out, publish=args.publish, connect=args.connect, run_id=args.run_id,
                       say=lambda s: print(s, flush=True))
    return 0 if run.result.completed else 1
