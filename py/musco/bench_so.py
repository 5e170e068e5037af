"""``musco bench static-optimization``: musco's activation static optimisation
against OpenSim 4.6's ``StaticOptimization`` (run through its ``AnalyzeTool``)
on the same gait case, in one command.

Case (default, bundled in ``models/Gait2392_Simbody/walk``; OpenSim's
``Pipelines/Gait2392_Simbody`` example): subject01's RRA-adjusted gait2392
(23 coordinates, 92 Thelen2003 muscles), its RRA walking kinematics (1 kHz),
ground reactions on ``calcn_r``/``calcn_l`` (``ExternalLoads``: force and point
in ground, plus a free torque) and the pelvis residual actuators
``gait2392_SO_Residual_Actuators.xml`` (3 PointActuator, 3 TorqueActuator,
controls in [−1, 1]). OpenSim: ``use_muscle_physiology = true``, activation
exponent 2, its default convergence criterion (1e-4) and iteration limit
(100), no low-pass filter.

Same inputs for both. OpenSim's AnalyzeTool takes the sampled coordinates as
q, speeds u from a degree-5 GCV spline of q, and StaticOptimization's target
accelerations u̇ from a degree-5 GCV spline of those u samples
(``SimbodyEngine::formCompleteStorages``, ``StaticOptimization::begin``); its
ExternalForces evaluate degree-3 GCV splines of the force, point and torque
columns at the frame time (``ExternalForce.cpp``). :func:`prepare_motion`
computes exactly those with OpenSim's own ``GCVSplineSet`` / ExternalForce
functions once, before timing; musco's frames then start from q, u, u̇ and
the ground-reaction values at the frame.

One musco frame (:meth:`MuscoStaticOptimization.frame`) is the same kind of
work as one OpenSim ``StaticOptimization::record``:

* τ required by the motion: inverse dynamics (``NativeModel.inverse_dynamics``)
  with gravity and the ground reactions applied as ExternalForce does (force at
  the ground point on the foot, torque on the foot);
* moment arms of all 92 muscles about all 23 coordinates
  (``NativeModel.moment_arm_matrix``, OpenSim's ``computeMomentArm``);
* each muscle's force at activation 1 with a rigid tendon
  (``NativeModel.rigid_tendon_active_fiber_forces``,
  ``Thelen2003Muscle::calcInextensibleTendonActiveFiberForce``);
* the residual actuators' generalised force per unit control at q
  (``NativeModel.load_generalized_forces``);
* the QP (``musco.control.StaticOptimizer``, Clarabel):
  ``min Σx²`` over the 92 muscle activations and the 6 residual controls,
  ``R·(a∘F) + B·(x_res·F_opt) = τ``, each control within its actuator's
  ``min_control … max_control`` — OpenSim's problem (its acceleration
  constraint is this one multiplied by M⁻¹; OpenSim drops the passive fibre
  force, so does musco here).

Timing: musco's frames are timed as the whole loop over the window (no file
I/O), best of ``repeat`` passes; OpenSim's as the wall time of
``AnalyzeTool.run()`` divided by the frames it recorded, which also includes
its ``initSystem``, splining the states and ground reactions, and writing the
result files (its model loading, in the tool's constructor, is not
included).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "DEFAULT_CASE_DIR",
    "Case",
    "Motion",
    "MuscoStaticOptimization",
    "OpenSimRun",
    "StaticOptimizationBenchmark",
    "bench_static_optimization",
    "default_case",
    "prepare_motion",
    "run_opensim_static_optimization",
]

DEFAULT_CASE_DIR = Path(__file__).resolve().parents[2] / "models" / "Gait2392_Simbody" / "walk"


@dataclass(frozen=True)
class Case:
    """Files and window of one static-optimisation case."""

    model: Path
    coordinates: Path
    external_loads: Path
    actuators: Path
    start: float
    end: float
    #: override the coordinates file's ``inDegrees`` header (None: trust it)
    coordinates_in_degrees: bool | None = None


def default_case(start: float = 0.6, end: float = 1.0, case_dir: str | os.PathLike[str] | None = None) -> Case:
    """The bundled gait2392 subject01 walking case over ``start … end`` [s]
    (the kinematics cover 0.5 … 1.999 s). The RRA kinematics file's header
    says ``inDegrees=no`` although its angles are in degrees (pelvis tilt
    4.5, hip flexion 19, …); both programs are given them as degrees."""
    d = Path(case_dir) if case_dir is not None else DEFAULT_CASE_DIR
    return Case(
        model=d / "subject01_simbody_adjusted.osim",
        coordinates=d / "subject01_walk1_RRA_Kinematics_q.sto",
        external_loads=d / "subject01_walk1_grf.xml",
        actuators=d / "gait2392_SO_Residual_Actuators.xml",
        start=start,
        end=end,
        coordinates_in_degrees=True,
    )


def _opensim() -> Any:
    """The ``opensim`` module, quiet (no opensim.log), or an ImportError saying how to install it."""
    from .oracle.opensim_forward import _opensim as oracle_opensim

    return oracle_opensim()


# --------------------------------------------------------------------------
# Inputs: files OpenSim can read from the work directory, and the motion
# --------------------------------------------------------------------------


def _drop_defaults(tree: ET.ElementTree) -> None:
    """Removes the document's ``<defaults>`` block. OpenSim installs the
    objects of such a block (these files carry a Thelen2003Muscle, a
    PointActuator, ...) as process-wide default objects when it reads the
    file, changing every model it loads afterwards in the same process. The
    objects in these files set every property themselves, so the block has
    no effect on them."""
    root = tree.getroot()
    for parent in root.iter():
        for child in list(parent):
            if child.tag == "defaults":
                parent.remove(child)


def prepared_actuators(case: Case, workdir: str | os.PathLike[str]) -> Path:
    """The residual-actuator file as given to OpenSim: without its
    ``<defaults>`` block (see :func:`_drop_defaults`)."""
    tree = ET.parse(case.actuators)
    _drop_defaults(tree)
    out = Path(workdir) / Path(case.actuators).name
    tree.write(out)
    return out


def _prepared_files(case: Case, workdir: Path) -> tuple[Path, Path]:
    """(coordinates, external loads) as given to OpenSim: the coordinates
    with the ``inDegrees`` header fixed if asked, the ExternalLoads with an
    absolute data-file path (OpenSim resolves it against the working
    directory) and without its ``<defaults>`` (see :func:`_drop_defaults`)."""
    for p in (case.model, case.coordinates, case.external_loads, case.actuators):
        if not Path(p).is_file():
            raise FileNotFoundError(f"{p}: no such file")
    coords = Path(case.coordinates)
    if case.coordinates_in_degrees is not None:
        lines = coords.read_text().splitlines(keepends=True)
        flag = "yes" if case.coordinates_in_degrees else "no"
        for i, line in enumerate(lines):
            if line.strip().lower() == "endheader":
                break
            if line.strip().startswith("inDegrees="):
                lines[i] = f"inDegrees={flag}\n"
        coords = workdir / coords.name
        coords.write_text("".join(lines))
    tree = ET.parse(case.external_loads)
    _drop_defaults(tree)
    node = tree.getroot().find(".//ExternalLoads/datafile")
    if node is None or not (node.text or "").strip():
        raise ValueError(f"{case.external_loads}: ExternalLoads has no <datafile>")
    data = Path(node.text.strip())
    if not data.is_absolute():
        data = Path(case.external_loads).resolve().parent / data
    node.text = str(data)
    loads = workdir / Path(case.external_loads).name
    tree.write(loads)
    return coords, loads


@dataclass
class Motion:
    """Per-frame inputs, frames in rows: q, u, u̇ (coordinates in the model's
    order, radians and metres) and each external force's force, point and
    torque in ground at the frame time."""

    times: np.ndarray
    coordinate_names: list[str]
    q: np.ndarray
    u: np.ndarray
    udot: np.ndarray
    load_bodies: list[str]
    forces: np.ndarray  # (frames, loads, 3)
    points: np.ndarray
    torques: np.ndarray


def _storage(osim: Any, times: np.ndarray, labels: list[str], values: np.ndarray) -> Any:
    st = osim.Storage()
    lab = osim.ArrayStr()
    for name in ["time", *labels]:
        lab.append(name)
    st.setColumnLabels(lab)
    for t, row in zip(times, values):
        v = osim.Vector(len(labels), 0.0)
        for j, x in enumerate(row):
            v.set(j, float(x))
        st.append(float(t), v)
    return st


def _spline_derivative(osim: Any, times: np.ndarray, labels: list[str], values: np.ndarray) -> np.ndarray:
    """First derivative, at the sample times, of OpenSim's degree-5 GCV
    spline of each column (``GCVSplineSet(5, store).constructStorage(1)``)."""
    d = osim.GCVSplineSet(5, _storage(osim, times, labels, values)).constructStorage(1)
    out = np.empty_like(values)
    for i in range(d.getSize()):
        data = d.getStateVector(i).getData()
        out[i] = [data.get(j) for j in range(len(labels))]
    return out


def prepare_motion(case: Case, workdir: str | os.PathLike[str]) -> Motion:
    """q, u, u̇ and ground reactions at every sample of the coordinates file
    inside ``case.start … case.end``, computed as OpenSim's AnalyzeTool and
    StaticOptimization do (see the module docstring); splines over the
    whole file, as OpenSim fits them."""
    osim = _opensim()
    workdir = Path(workdir)
    coords_file, loads_file = _prepared_files(case, workdir)
    model = osim.Model(str(case.model))
    external = osim.ExternalLoads(str(loads_file), True)
    model.addModelComponent(external)
    model.initSystem()
    store = osim.Storage(str(coords_file))
    if store.isInDegrees():
        model.getSimbodyEngine().convertDegreesToRadians(store)
    labels = [store.getColumnLabels().get(i) for i in range(1, store.getColumnLabels().getSize())]
    n = store.getSize()
    times = np.array([store.getStateVector(i).getTime() for i in range(n)])
    raw = np.array([[store.getStateVector(i).getData().get(j) for j in range(len(labels))] for i in range(n)])
    cs = model.getCoordinateSet()
    names = [cs.get(i).getName() for i in range(cs.getSize())]
    missing = [c for c in names if c not in labels]
    if missing:
        raise ValueError(f"{case.coordinates}: no column for coordinate(s) {', '.join(missing)}")
    q = raw[:, [labels.index(c) for c in names]]
    u = _spline_derivative(osim, times, names, q)
    udot = _spline_derivative(osim, times, names, u)
    keep = (times >= case.start - 1e-9) & (times <= case.end + 1e-9)
    if not keep.any():
        raise ValueError(f"no sample of {case.coordinates} in {case.start:g} … {case.end:g} s")
    t = times[keep]
    bodies, forces, points, torques = [], [], [], []
    for i in range(external.getSize()):
        ef = osim.ExternalForce.safeDownCast(external.get(i))
        if ef is None:
            continue
        for frame_name in (ef.getForceExpressedInBodyName(), ef.getPointExpressedInBodyName()):
            if frame_name != "ground":
                raise ValueError(f"{case.external_loads}: {ef.getName()}: only force and point expressed in ground are supported")
        bodies.append(ef.getAppliedToBodyName())
        vec = lambda v: [v.get(0), v.get(1), v.get(2)]  # noqa: E731
        forces.append([vec(ef.getForceAtTime(float(x))) if ef.appliesForce() else [0.0] * 3 for x in t])
        points.append([vec(ef.getPointAtTime(float(x))) if ef.specifiesPoint() else [0.0] * 3 for x in t])
        torques.append([vec(ef.getTorqueAtTime(float(x))) if ef.appliesTorque() else [0.0] * 3 for x in t])
        if ef.appliesForce() and not ef.specifiesPoint():
            raise ValueError(f"{case.external_loads}: {ef.getName()}: a force without a point (body origin) is not supported")
    tr = lambda a: np.ascontiguousarray(np.transpose(np.array(a, dtype=float).reshape(len(bodies), len(t), 3), (1, 0, 2)))  # noqa: E731
    return Motion(t, names, np.ascontiguousarray(q[keep]), np.ascontiguousarray(u[keep]), np.ascontiguousarray(udot[keep]),
                  bodies, tr(forces), tr(points), tr(torques))


# --------------------------------------------------------------------------
# Residual actuators (OpenSim ForceSet file)
# --------------------------------------------------------------------------


@dataclass
class Actuator:
    """A non-muscle actuator of the static optimisation: its generalised
    force is ``control · optimal_force · column(q)``."""

    name: str
    kind: str  # "PointActuator" | "TorqueActuator" | "CoordinateActuator"
    optimal_force: float
    min_control: float
    max_control: float
    body: str = ""
    vector: tuple[float, float, float] = (0.0, 0.0, 0.0)  # direction or axis (ground)
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)  # in body (point_is_global false) or ground
    point_is_global: bool = False
    body_b: str = ""
    coordinate: str = ""


def _floats(text: str | None, default: tuple[float, ...]) -> tuple[float, ...]:
    if text is None or not text.strip():
        return default
    return tuple(float(x.replace("infinity", "inf")) for x in text.split())


def _bool(text: str | None, default: bool) -> bool:
    return default if text is None or not text.strip() else text.strip().lower() == "true"


def read_actuators(path: str | os.PathLike[str]) -> list[Actuator]:
    """The enabled PointActuator, TorqueActuator and CoordinateActuator of an
    OpenSim ForceSet file (e.g. gait2392_SO_Residual_Actuators.xml)."""
    root = ET.parse(path).getroot()
    objects = root.find("ForceSet/objects")
    if objects is None:
        raise ValueError(f"{path}: no ForceSet/objects")
    out = []
    for o in objects:
        def text(tag: str) -> str | None:
            e = o.find(tag)
            return None if e is None else e.text

        if _bool(text("isDisabled"), False) or not _bool(text("appliesForce"), True):
            continue
        common = dict(
            name=o.get("name", ""), kind=o.tag, optimal_force=_floats(text("optimal_force"), (1.0,))[0],
            min_control=_floats(text("min_control"), (-math.inf,))[0], max_control=_floats(text("max_control"), (math.inf,))[0],
        )
        if o.tag == "PointActuator":
            if not _bool(text("force_is_global"), False):
                raise ValueError(f"{path}: {common['name']}: only force_is_global = true is supported")
            d = np.array(_floats(text("direction"), (-1.0, 0.0, 0.0)))
            out.append(Actuator(**common, body=(text("body") or "").strip(), vector=tuple(d / np.linalg.norm(d)),
                                point=_floats(text("point"), (0.0, 0.0, 0.0)), point_is_global=_bool(text("point_is_global"), False)))
        elif o.tag == "TorqueActuator":
            if not _bool(text("torque_is_global"), True):
                raise ValueError(f"{path}: {common['name']}: only torque_is_global = true is supported")
            a = np.array(_floats(text("axis"), (0.0, 0.0, 1.0)))
            out.append(Actuator(**common, body=(text("bodyA") or "").strip(), body_b=(text("bodyB") or "").strip(),
                                vector=tuple(a / np.linalg.norm(a))))
        elif o.tag == "CoordinateActuator":
            out.append(Actuator(**common, coordinate=(text("coordinate") or "").strip()))
        else:
            raise ValueError(f"{path}: {o.tag} '{common['name']}' is not supported (PointActuator, TorqueActuator, CoordinateActuator)")
    return out


# --------------------------------------------------------------------------
# musco
# --------------------------------------------------------------------------


class MuscoStaticOptimization:
    """musco's per-frame static optimisation of a :class:`Case` (see the
    module docstring for what one frame computes)."""

    def __init__(self, case: Case, motion: Motion, muscle_bounds: tuple[np.ndarray, np.ndarray] | None = None,
                 tolerance: float = 1e-8, max_iter: int = 100) -> None:
        from . import _native
        from .control import StaticOptimizer

        self.native = nat = _native.NativeModel.from_osim(str(case.model))
        self.motion = motion
        if nat.coordinate_names != motion.coordinate_names:
            raise ValueError("the motion's coordinates are not in the model's order")
        self.muscle_names = nat.muscle_names
        self.nq, self.nm = len(nat.coordinate_names), len(self.muscle_names)
        bodies = nat.body_names
        self.load_bodies = [bodies.index(b) for b in motion.load_bodies]
        self.actuators = read_actuators(case.actuators)
        # Loads of the residuals' unit controls: (rows of load_generalized_forces) -> actuator column.
        rows_body: list[tuple[int, list[float], list[float], list[float], int, float]] = []
        rows_ground: list[tuple[int, list[float], list[float], list[float], int, float]] = []
        self.coordinate_columns: list[tuple[int, int]] = []
        for j, a in enumerate(self.actuators):
            if a.kind == "CoordinateActuator":
                self.coordinate_columns.append((j, nat.coordinate_names.index(a.coordinate)))
            elif a.kind == "PointActuator":
                rows = rows_ground if a.point_is_global else rows_body
                rows.append((bodies.index(a.body), list(a.vector), list(a.point), [0.0] * 3, j, 1.0))
            else:  # TorqueActuator: +axis on bodyA, −axis on bodyB
                rows_body.append((bodies.index(a.body), [0.0] * 3, [0.0] * 3, list(a.vector), j, 1.0))
                if a.body_b and a.body_b != "ground":
                    rows_body.append((bodies.index(a.body_b), [0.0] * 3, [0.0] * 3, list(a.vector), j, -1.0))
        self._load_sets = []
        for rows, in_body in ((rows_body, True), (rows_ground, False)):
            if rows:
                cols = [self.nm + r[4] for r in rows]
                sign = np.array([r[5] for r in rows])
                simple = len(set(cols)) == len(cols) and bool(np.all(sign == 1.0))
                self._load_sets.append((
                    [r[0] for r in rows], np.array([r[1] for r in rows]), np.array([r[2] for r in rows]),
                    np.array([r[3] for r in rows]), in_body, cols, sign, simple,
                    slice(cols[0], cols[-1] + 1) if simple and cols == list(range(cols[0], cols[-1] + 1)) else None,
                ))
        na = len(self.actuators)
        if muscle_bounds is None:
            lo_m, hi_m = np.zeros(self.nm), np.ones(self.nm)
        else:
            lo_m, hi_m = (np.asarray(b, dtype=float) for b in muscle_bounds)
        self.lower = np.concatenate([lo_m, [a.min_control for a in self.actuators]])
        self.upper = np.concatenate([hi_m, [a.max_control for a in self.actuators]])
        self.A = np.zeros((self.nq, self.nm + na))
        self.force = np.concatenate([np.zeros(self.nm), [a.optimal_force for a in self.actuators]])
        self.zero = np.zeros(self.nm + na)
        for j, c in self.coordinate_columns:
            self.A[c, self.nm + j] = 1.0
        # Sparsity of the constraint matrix: the entries above 1e-10 (m, or
        # per unit force) at any frame of the motion. The rest (a muscle
        # about a coordinate it does not span, e.g. the pelvis', is 0 up to
        # rounding, |r| < 1e-15) is set to 0 in every frame.
        pattern = np.zeros_like(self.A, dtype=bool)
        for k in range(len(motion.times)):
            self.A[:, : self.nm] = nat.moment_arm_matrix(motion.q[k])
            self.residual_columns(motion.q[k])
            pattern |= np.abs(self.A) > 1e-10
        self.pattern = pattern
        self._muscle_mask = pattern[:, : self.nm].astype(float)
        self._residual_mask = pattern[:, self.nm :].astype(float)
        self.optimizer = StaticOptimizer(self.nq, self.nm + na, reserve_optimal_force=None, activation_min=self.lower,
                                         activation_max=self.upper, tolerance=tolerance, max_iter=max_iter,
                                         moment_arm_pattern=pattern)

    def residual_columns(self, q: np.ndarray) -> None:
        """Writes the residual actuators' generalised force per unit force
        at q into their columns of ``self.A``."""
        for bodies, f, p, t, in_body, cols, sign, simple, block in self._load_sets:
            g = self.native.load_generalized_forces(q, bodies, f, p, t, in_body)
            if block is not None:
                self.A[:, block] = g.T
            elif simple:
                self.A[:, cols] = g.T
            else:
                for c in set(cols):
                    self.A[:, c] = 0.0
                for k, c in enumerate(cols):
                    self.A[:, c] += sign[k] * g[k]

    def frame(self, k: int) -> Any:
        """One frame: τ, moment arms, active forces, residual columns, QP.
        Returns the StaticOptimizationResult (controls: activations of the
        muscles then the residual controls)."""
        m, nat = self.motion, self.native
        q, u = m.q[k], m.u[k]
        tau = nat.inverse_dynamics(q, u, m.udot[k], self.load_bodies, m.forces[k], m.points[k], m.torques[k])
        np.multiply(nat.moment_arm_matrix(q), self._muscle_mask, out=self.A[:, : self.nm])
        self.force[: self.nm] = nat.rigid_tendon_active_fiber_forces(q, u)
        self.residual_columns(q)
        self.A[:, self.nm :] *= self._residual_mask
        return self.optimizer.solve(tau, self.A, self.force, self.zero)

    def run(self) -> tuple[np.ndarray, list[str], float]:
        """All frames: (controls (frames, muscles + residuals), statuses, wall time [s])."""
        n = len(self.motion.times)
        out = np.empty((n, self.nm + len(self.actuators)))
        statuses = []
        t0 = time.perf_counter()
        for k in range(n):
            r = self.frame(k)
            out[k] = r.activations
            statuses.append(r.status)
        return out, statuses, time.perf_counter() - t0

    def breakdown(self) -> dict[str, float]:
        """Mean time [s] per frame of each part (one pass over the frames)."""
        m, nat = self.motion, self.native
        parts = dict.fromkeys(("inverse dynamics", "moment arms", "active forces", "residual columns", "QP"), 0.0)
        n = len(m.times)
        for k in range(n):
            q, u = m.q[k], m.u[k]
            t0 = time.perf_counter()
            tau = nat.inverse_dynamics(q, u, m.udot[k], self.load_bodies, m.forces[k], m.points[k], m.torques[k])
            t1 = time.perf_counter()
            np.multiply(nat.moment_arm_matrix(q), self._muscle_mask, out=self.A[:, : self.nm])
            t2 = time.perf_counter()
            self.force[: self.nm] = nat.rigid_tendon_active_fiber_forces(q, u)
            t3 = time.perf_counter()
            self.residual_columns(q)
            self.A[:, self.nm :] *= self._residual_mask
            t4 = time.perf_counter()
            self.optimizer.solve(tau, self.A, self.force, self.zero)
            t5 = time.perf_counter()
            for name, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
                parts[name] += dt / n
        return parts


# --------------------------------------------------------------------------
# OpenSim
# --------------------------------------------------------------------------


@dataclass
class OpenSimRun:
    """OpenSim's StaticOptimization results and timing."""

    times: np.ndarray
    names: list[str]
    controls: np.ndarray  # (frames, actuators): activations and residual controls
    forces: np.ndarray  # (frames, actuators) [N or N·m]
    run_seconds: float  # AnalyzeTool.run()
    load_seconds: float  # AnalyzeTool(setup) (model loading)
    results_dir: Path


def run_opensim_static_optimization(case: Case, workdir: str | os.PathLike[str], convergence: float = 1e-4,
                                    max_iterations: int = 100) -> OpenSimRun:
    """OpenSim's StaticOptimization of ``case`` through an AnalyzeTool
    (use_muscle_physiology, exponent 2; residual force set appended to the
    model's; coordinates not filtered). Results in ``workdir/so``.

    It runs in a separate Python process, so that OpenSim's process-wide
    state (default objects read from XML ``<defaults>`` blocks, its logger)
    stays out of the caller's process and OpenSim is timed on its own; the
    files it reads are the prepared copies without ``<defaults>`` (see
    :func:`_drop_defaults`)."""
    import musco

    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    job = workdir / "opensim_job.json"
    fields = {k: (str(v) if isinstance(v, Path) else v) for k, v in case.__dict__.items()}
    job.write_text(json.dumps({"case": fields, "workdir": str(workdir), "convergence": convergence,
                               "max_iterations": max_iterations}))
    r = subprocess.run([sys.executable, "-m", "musco.bench_so", "--opensim-job", str(job)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"OpenSim's StaticOptimization (separate process) failed:\n{r.stderr[-4000:]}")
    timing = json.loads((workdir / "opensim_timing.json").read_text())
    results = workdir / "so"
    act = musco.read_sto(results / "so_StaticOptimization_activation.sto")
    frc = musco.read_sto(results / "so_StaticOptimization_force.sto")
    names = list(act.labels)
    controls = np.asarray(act.data, dtype=float)
    forces = np.column_stack([np.asarray(frc[n], dtype=float) for n in names])
    return OpenSimRun(np.asarray(act.time, dtype=float), names, controls, forces, timing["run_seconds"],
                      timing["load_seconds"], results)


def _opensim_job(job_file: str) -> None:
    """The OpenSim side of :func:`run_opensim_static_optimization` (in its
    own process): runs the AnalyzeTool and writes ``opensim_timing.json``."""
    spec = json.loads(Path(job_file).read_text())
    c = dict(spec["case"])
    for k in ("model", "coordinates", "external_loads", "actuators"):
        c[k] = Path(c[k])
    case = Case(**c)
    osim = _opensim()
    workdir = Path(spec["workdir"])
    convergence, max_iterations = spec["convergence"], spec["max_iterations"]
    coords, loads = _prepared_files(case, workdir)
    so = osim.StaticOptimization()
    so.setStartTime(case.start)
    so.setEndTime(case.end)
    so.setUseModelForceSet(True)
    so.setUseMusclePhysiology(True)
    so.setActivationExponent(2.0)
    so.setConvergenceCriterion(convergence)
    so.setMaxIterations(max_iterations)
    tool = osim.AnalyzeTool()
    tool.setName("so")
    tool.setModelFilename(str(Path(case.model).resolve()))
    files = osim.ArrayStr()
    files.append(str(prepared_actuators(case, workdir).resolve()))
    tool.setForceSetFiles(files)
    tool.setReplaceForceSet(False)
    tool.setExternalLoadsFileName(str(loads))
    tool.setCoordinatesFileName(str(coords))
    tool.setLowpassCutoffFrequency(-1.0)
    tool.setInitialTime(case.start)
    tool.setFinalTime(case.end)
    tool.setOutputPrecision(16)
    results = workdir / "so"
    tool.setResultsDir(str(results))
    tool.getAnalysisSet().cloneAndAppend(so)
    setup = workdir / "setup_so.xml"
    tool.printToXML(str(setup))
    t0 = time.perf_counter()
    run_tool = osim.AnalyzeTool(str(setup))
    t1 = time.perf_counter()
    if not run_tool.run():
        raise RuntimeError("OpenSim's AnalyzeTool.run() failed")
    t2 = time.perf_counter()
    (workdir / "opensim_timing.json").write_text(json.dumps({"run_seconds": t2 - t1, "load_seconds": t1 - t0}))


def opensim_muscle_bounds(case: Case) -> tuple[np.ndarray, np.ndarray]:
    """The muscles' min_control / max_control as OpenSim reads them (the
    bounds of OpenSim's problem), in model order."""
    osim = _opensim()
    model = osim.Model(str(case.model))
    ms = model.getMuscles()
    return (np.array([ms.get(i).getMinControl() for i in range(ms.getSize())]),
            np.array([ms.get(i).getMaxControl() for i in range(ms.getSize())]))


# --------------------------------------------------------------------------
# The benchmark
# --------------------------------------------------------------------------


@dataclass
class StaticOptimizationBenchmark:
    case: Case
    frames: int
    n_muscles: int
    musco_seconds: float  # best pass over all frames
    repeat: int
    opensim_seconds: float  # AnalyzeTool.run()
    opensim_frames: int
    opensim_load_seconds: float
    breakdown: dict[str, float]
    statuses: dict[str, int]
    max_activation_difference: float
    max_activation_difference_muscle: str
    max_activation_difference_time: float
    median_activation_difference: float
    compared_frames: int
    max_residual_control_musco: float
    max_residual_control_opensim: float
    prepare_seconds: float
    #: AnalyzeTool.run() over a one-frame window (its fixed cost), or None
    opensim_one_frame_seconds: float | None
    musco_controls: np.ndarray = field(repr=False)
    opensim: OpenSimRun = field(repr=False)
    motion: Motion = field(repr=False)

    @property
    def musco_fps(self) -> float:
        return self.frames / self.musco_seconds

    @property
    def opensim_fps(self) -> float:
        return self.opensim_frames / self.opensim_seconds

    @property
    def ratio(self) -> float:
        return self.musco_fps / self.opensim_fps

    def report(self) -> list[str]:
        c = self.case
        lines = [
            f"case      {Path(c.model).name}: {self.frames} frames, t = {c.start:g}..{c.end:g} s; "
            f"{self.n_muscles} muscles, {self.musco_controls.shape[1] - self.n_muscles} residual actuators "
            f"({Path(c.actuators).name}), ground reactions {Path(c.external_loads).name}",
            f"musco     {self.musco_fps:9.1f} frames/s  ({self.musco_seconds * 1e3 / self.frames:.3f} ms/frame, best of "
            f"{self.repeat}; inverse dynamics + all moment arms + rigid-tendon forces + residual columns + Clarabel QP; "
            f"inputs splined beforehand in {self.prepare_seconds:.2f} s)",
            "          per frame: " + ", ".join(f"{k} {v * 1e6:.0f} us" for k, v in self.breakdown.items()),
            f"opensim   {self.opensim_fps:9.1f} frames/s  ({self.opensim_seconds:.2f} s AnalyzeTool.run() / {self.opensim_frames} frames; "
            f"includes initSystem, GCV splines, IPOPT, result files; model loading {self.opensim_load_seconds:.2f} s not included)",
            f"ratio     {self.ratio:.3g}x  (musco frames/s / OpenSim frames/s)",
        ]
        if self.opensim_one_frame_seconds is not None and self.opensim_frames > 1:
            marginal = (self.opensim_seconds - self.opensim_one_frame_seconds) / (self.opensim_frames - 1)
            lines.append(
                f"opensim   {1 / marginal:9.1f} frames/s  per additional frame (a one-frame run takes "
                f"{self.opensim_one_frame_seconds:.2f} s); ratio {self.musco_fps * marginal:.3g}x against that"
            )
        lines += [
            "status    musco: " + ", ".join(f"{k} {v}" for k, v in sorted(self.statuses.items())),
            f"max |da|  {self.max_activation_difference:.3g} ({self.max_activation_difference_muscle} at t = "
            f"{self.max_activation_difference_time:g} s); median over frames of the per-frame max {self.median_activation_difference:.3g}; "
            f"{self.compared_frames} frames where musco solved (informational: OpenSim stops IPOPT at convergence 1e-4)",
            f"residuals max |control|: musco {self.max_residual_control_musco:.3g}, OpenSim {self.max_residual_control_opensim:.3g} (bounds ±1)",
        ]
        return lines


def bench_static_optimization(case: Case | None = None, repeat: int = 3, convergence: float = 1e-4, max_iterations: int = 100,
                              workdir: str | os.PathLike[str] | None = None,
                              opensim_overhead: bool = True) -> StaticOptimizationBenchmark:
    """Runs both on ``case`` (default :func:`default_case`) and compares
    them; with ``opensim_overhead`` also OpenSim over one frame, to report
    its cost per additional frame."""
    case = case or default_case()
    with tempfile.TemporaryDirectory(prefix="musco-bench-so-") as tmp:
        work = Path(workdir) if workdir is not None else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        motion = prepare_motion(case, work)
        prepare = time.perf_counter() - t0
        bounds = opensim_muscle_bounds(case)
        so = MuscoStaticOptimization(case, motion, muscle_bounds=bounds)
        best = math.inf
        controls, statuses = None, None
        for _ in range(repeat):
            controls, statuses, wall = so.run()
            best = min(best, wall)
        assert controls is not None and statuses is not None
        parts = so.breakdown()
        osr = run_opensim_static_optimization(case, work, convergence=convergence, max_iterations=max_iterations)
        one = None
        if opensim_overhead:
            one_case = Case(case.model, case.coordinates, case.external_loads, case.actuators, float(motion.times[0]),
                            float(motion.times[0]), case.coordinates_in_degrees)
            (work / "one").mkdir(exist_ok=True)
            one = run_opensim_static_optimization(one_case, work / "one", convergence=convergence,
                                                  max_iterations=max_iterations).run_seconds
    names = so.muscle_names + [a.name for a in so.actuators]
    missing = [n for n in names if n not in osr.names]
    if missing:
        raise RuntimeError(f"OpenSim's results lack {', '.join(missing)}")
    os_controls = osr.controls[:, [osr.names.index(n) for n in names]]
    # Frames of OpenSim's results by time.
    idx = np.array([int(np.argmin(np.abs(motion.times - t))) for t in osr.times])
    if not np.allclose(motion.times[idx], osr.times, atol=1e-6):
        raise RuntimeError("OpenSim's frame times do not match the coordinates' samples")
    solved = np.array([statuses[k] == "Solved" for k in idx])
    nm = so.nm
    diff = np.abs(controls[idx, :nm] - os_controls[:, :nm])
    dmask = diff[solved] if solved.any() else diff
    kmax, mmax = np.unravel_index(int(np.argmax(dmask)), dmask.shape)
    times_solved = osr.times[solved] if solved.any() else osr.times
    counts: dict[str, int] = {}
    for s in statuses:
        counts[s] = counts.get(s, 0) + 1
    return StaticOptimizationBenchmark(
        case=case, frames=len(motion.times), n_muscles=nm, musco_seconds=best, repeat=repeat, opensim_seconds=osr.run_seconds,
        opensim_frames=len(osr.times), opensim_load_seconds=osr.load_seconds, breakdown=parts, statuses=counts,
        max_activation_difference=float(dmask.max()), max_activation_difference_muscle=so.muscle_names[mmax],
        max_activation_difference_time=float(times_solved[kmax]),
        median_activation_difference=float(np.median(dmask.max(axis=1))), compared_frames=int(solved.sum()),
        max_residual_control_musco=float(np.abs(controls[:, nm:]).max()) if controls.shape[1] > nm else 0.0,
        max_residual_control_opensim=float(np.abs(os_controls[:, nm:]).max()) if os_controls.shape[1] > nm else 0.0,
        prepare_seconds=prepare, opensim_one_frame_seconds=one, musco_controls=controls, opensim=osr, motion=motion,
    )


if __name__ == "__main__":  # the OpenSim worker of run_opensim_static_optimization
    if len(sys.argv) == 3 and sys.argv[1] == "--opensim-job":
        _opensim_job(sys.argv[2])
    else:
        sys.exit("usage: python -m musco.bench_so --opensim-job JOB.json")
