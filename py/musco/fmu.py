"""The musco plant as an FMI 2.0 co-simulation FMU.

:func:`build_fmu` packs a model into ``plant.fmu``::

    modelDescription.xml          written by the FMU library from its variable table
    binaries/<platform>/musco_plant.so   the one shared library for every model
    resources/<model>.osim        the model, loaded by fmi2Instantiate
    resources/musco_fmu.txt       model file name and output groups
    documentation/README.md       the FMU's variables, equations and limits

The shared library is the ``musco-fmu`` crate (``libmusco_plant.so``). It is
found, in this order, at ``$MUSCO_FMU_LIBRARY``; next to this module
(``musco/_fmu/``, for packaged builds); or built from the source tree this
package lives in with ``cargo build --release -p musco-fmu`` (cargo decides
whether anything needs rebuilding; the path comes from ``cargo metadata``, so
``$CARGO_TARGET_DIR`` is honoured). Without any of these,
:class:`FmuLibraryNotFound` says what to do.
"""

from __future__ import annotations

import ctypes
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import MuscoError

__all__ = [
    "FmuBuildError",
    "FmuLibraryNotFound",
    "MODEL_IDENTIFIER",
    "OUTPUT_GROUPS",
    "FmuBenchmark",
    "bench_fmu",
    "build_fmu",
    "fmu_library",
    "input_variables",
    "run_fmu_loop",
]

#: The FMU's modelIdentifier (name of the shared library inside the FMU).
MODEL_IDENTIFIER = "musco_plant"

#: Output groups an FMU can expose (``--outputs``); all by default.
OUTPUT_GROUPS = ("q", "u", "activation", "fiber_length", "fiber_velocity", "tendon_force", "mtu_length", "com", "contact")

_REPO = Path(__file__).resolve().parents[2]


class FmuBuildError(MuscoError, RuntimeError):
    """An FMU could not be built (bad model, bad options, unwritable output)."""


class FmuLibraryNotFound(FmuBuildError):
    """Neither a prebuilt FMU library nor cargo and musco's source tree are available."""


def _platform() -> tuple[str, str]:
    """(FMI 2.0 platform folder, shared-library suffix) of this machine."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = platform.system()
    if system == "Linux":
        return f"linux{bits}", ".so"
    if system == "Darwin":
        return f"darwin{bits}", ".dylib"
    if system == "Windows":
        return f"win{bits}", ".dll"
    raise FmuBuildError(f"no FMI 2.0 platform name for {system}")


def _library_file_name() -> str:
    _, ext = _platform()
    return f"{'' if ext == '.dll' else 'lib'}{MODEL_IDENTIFIER}{ext}"


_built: dict[str, Path] = {}


def _cargo_build(repo: Path, cargo: str) -> Path:
    """Builds the FMU library in the source tree ``repo`` (once per process) and returns its path."""
    key = str(repo)
    if key in _built and _built[key].is_file():
        return _built[key]
    meta = subprocess.run([cargo, "metadata", "--format-version", "1", "--no-deps"], cwd=repo,
                          capture_output=True, text=True)
    if meta.returncode != 0:
        raise FmuBuildError(f"cargo metadata failed in {repo}: {meta.stderr.strip()[-2000:]}")
    import json

    target = Path(json.loads(meta.stdout)["target_directory"])
    build = subprocess.run([cargo, "build", "--release", "-p", "musco-fmu"], cwd=repo, capture_output=True, text=True)
    if build.returncode != 0:
        raise FmuBuildError(f"cargo build --release -p musco-fmu failed in {repo}:\n{build.stderr.strip()[-4000:]}")
    lib = target / "release" / _library_file_name()
    if not lib.is_file():
        raise FmuBuildError(f"cargo built musco-fmu but {lib} is missing")
    _built[key] = lib
    return lib


def fmu_library() -> Path:
    """Path of the FMU shared library (see the module doc for where it is looked for)."""
    env = os.environ.get("MUSCO_FMU_LIBRARY")
    if env:
        p = Path(env)
        if not p.is_file():
            raise FmuLibraryNotFound(f"MUSCO_FMU_LIBRARY={env}: no such file")
        return p
    packaged = Path(__file__).resolve().parent / "_fmu" / _library_file_name()
    if packaged.is_file():
        return packaged
    if (_REPO / "crates" / "musco-fmu" / "Cargo.toml").is_file():
        cargo = shutil.which("cargo") or (str(Path.home() / ".cargo" / "bin" / "cargo")
                                          if (Path.home() / ".cargo" / "bin" / "cargo").is_file() else None)
        if cargo is None:
            raise FmuLibraryNotFound(
                f"building an FMU needs the musco-fmu library: cargo (Rust) is not on PATH to build it "
                f"from {_REPO}; install Rust or set MUSCO_FMU_LIBRARY to a built {_library_file_name()}")
        return _cargo_build(_REPO, cargo)
    raise FmuLibraryNotFound(
        f"building an FMU needs the musco-fmu library ({_library_file_name()}): set MUSCO_FMU_LIBRARY to a "
        "built one, or install musco from its source tree with Rust available")


def _build_files(lib: Path, model: Path, outputs: str | None) -> tuple[str, str]:
    """(modelDescription.xml, resources/musco_fmu.txt) from the library's variable table."""
    dll = ctypes.CDLL(str(lib))
    f = dll.musco_fmu_build_files
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_void_p),
                  ctypes.POINTER(ctypes.c_void_p)]
    free = dll.musco_fmu_free_string
    free.argtypes = [ctypes.c_void_p]
    free.restype = None
    xml, cfg, err = ctypes.c_void_p(), ctypes.c_void_p(), ctypes.c_void_p()
    rc = f(os.fsencode(model), None if outputs is None else outputs.encode(), ctypes.byref(xml), ctypes.byref(cfg),
           ctypes.byref(err))

    def take(p: ctypes.c_void_p) -> str:
        if not p.value:
            return ""
        s = ctypes.string_at(p.value).decode("utf-8", "replace")
        free(p)
        return s

    if rc != 0:
        raise FmuBuildError(f"{model}: {take(err) or 'the FMU library failed'}")
    return take(xml), take(cfg)


def _outputs_text(outputs: str | Sequence[str] | None) -> str | None:
    if outputs is None:
        return None
    names = [s.strip() for s in (outputs.split(",") if isinstance(outputs, str) else outputs) if s.strip()]
    bad = [n for n in names if n not in OUTPUT_GROUPS and n != "all"]
    if bad or not names:
        raise ValueError(f"unknown output group(s) {', '.join(map(repr, bad)) or '(none given)'}; "
                         f"choose from {', '.join(OUTPUT_GROUPS)} or all")
    return ",".join(names)


def build_fmu(model_path: str | os.PathLike[str], out_path: str | os.PathLike[str],
              outputs: str | Sequence[str] | None = None) -> Path:
    """Writes an FMI 2.0 co-simulation FMU of the model ``model_path`` to ``out_path``.

    ``outputs`` chooses the output groups (names from :data:`OUTPUT_GROUPS`, a
    comma-separated string or a sequence; default all). Returns the FMU's path.
    Raises :class:`musco.ModelError` for a model musco cannot load,
    :class:`ValueError` for unknown output groups and :class:`FmuBuildError`
    (or :class:`FmuLibraryNotFound`) when the FMU cannot be built.
    """
    model = Path(model_path)
    out = Path(out_path)
    if not model.is_file():
        raise FileNotFoundError(f"model {model}: no such file")
    if out.is_dir():
        raise IsADirectoryError(f"FMU path {out} is a directory")
    text = _outputs_text(outputs)
    try:  # the engine's own error class, with file/component/field, when it is built
        from .model import Model, native_available

        if native_available():
            Model.from_osim(str(model))
    except ImportError:  # pragma: no cover
        pass
    lib = fmu_library()
    xml, cfg = _build_files(lib, model.resolve(), text)
    folder, ext = _platform()
    doc = _REPO / "fmu" / "README.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=out.name + ".", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", xml)
            z.write(lib, f"binaries/{folder}/{MODEL_IDENTIFIER}{ext}")
            z.write(model, f"resources/{model.name}")
            z.writestr("resources/musco_fmu.txt", cfg)
            if doc.is_file():
                z.write(doc, "documentation/README.md")
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


# ---------------------------------------------------------------- benchmark

@dataclass(frozen=True)
class FmuBenchmark:
    """Timing of an FMU driven at a fixed communication step against ``Model.simulate``."""

    model: str
    t_end: float
    step: float
    accuracy: float
    fmu_seconds: float
    simulate_seconds: float
    simulate_seconds_coarse: float
    n_steps: int

    @property
    def ratio(self) -> float:
        """FMU time / ``musco simulate`` time at the same report interval."""
        return self.fmu_seconds / self.simulate_seconds if self.simulate_seconds > 0 else math.inf

    @property
    def ratio_coarse(self) -> float:
        """FMU time / ``musco simulate`` time at its default report interval (0.01 s)."""
        return self.fmu_seconds / self.simulate_seconds_coarse if self.simulate_seconds_coarse > 0 else math.inf


def _unquote(part: str) -> str:
    """A structured-name part without its quotes and escapes."""
    if len(part) >= 2 and part[0] == part[-1] == "'":
        out, i, body = [], 0, part[1:-1]
        while i < len(body):
            if body[i] == "\\" and i + 1 < len(body):
                i += 1
            out.append(body[i])
            i += 1
        return "".join(out)
    return part


def input_variables(model_description: Any) -> dict[str, str]:
    """Actuator name -> FMU input variable name (``excitation.<muscle>`` / ``control.<actuator>``)
    of an fmpy model description."""
    out = {}
    for v in model_description.modelVariables:
        if v.causality == "input" and v.name.startswith(("excitation.", "control.")):
            _, _, part = v.name.partition(".")
            out[_unquote(part)] = v.name
    return out


def run_fmu_loop(fmu_path: str | os.PathLike[str], inputs: Mapping[str, float], t_end: float, step: float,
                 accuracy: float | None = None, outputs: Sequence[str] | None = None,
                 unzip_dir: str | None = None) -> tuple[float, Any, list[str]]:
    """Drives an FMU with fmpy's ``FMU2Slave`` from a loop over preallocated
    ctypes buffers (constant ``inputs``, set before every step); returns
    (seconds from fmi2SetupExperiment to the last step, outputs array
    (n_steps + 1, n_outputs), output names)."""
    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2False, fmi2Real, fmi2ValueReference

    md = read_model_description(str(fmu_path))
    by_name = {v.name: v for v in md.modelVariables}
    out_names = list(outputs) if outputs is not None else [v.name for v in md.modelVariables if v.causality == "output"]
    unknown = [n for n in list(inputs) + out_names if n not in by_name]
    if unknown:
        raise KeyError(f"{fmu_path}: no variable(s) {', '.join(unknown)}")
    tmp = unzip_dir or extract(str(fmu_path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="bench")
    try:
        fmu.instantiate()
        t0 = time.perf_counter()
        fmu.setupExperiment(startTime=0.0)
        if accuracy is not None:
            fmu.setReal([by_name["accuracy"].valueReference], [accuracy])
        fmu.enterInitializationMode()
        in_vr = (fmi2ValueReference * len(inputs))(*[by_name[n].valueReference for n in inputs])
        in_val = (fmi2Real * len(inputs))(*inputs.values())
        fmu.fmi2SetReal(fmu.component, in_vr, len(inputs), in_val)
        fmu.exitInitializationMode()
        n_out = len(out_names)
        out_vr = (fmi2ValueReference * n_out)(*[by_name[n].valueReference for n in out_names])
        out_val = (fmi2Real * n_out)()
        n_steps = int(round(t_end / step))
        rows = np.empty((n_steps + 1, n_out))
        view = np.ctypeslib.as_array(out_val)
        set_real, do_step, get_real, comp = fmu.fmi2SetReal, fmu.fmi2DoStep, fmu.fmi2GetReal, fmu.component
        n_in = len(inputs)
        get_real(comp, out_vr, n_out, out_val)
        rows[0] = view
        for k in range(n_steps):
            set_real(comp, in_vr, n_in, in_val)
            do_step(comp, k * step, step, fmi2False)
            get_real(comp, out_vr, n_out, out_val)
            rows[k + 1] = view
        seconds = time.perf_counter() - t0
        fmu.terminate()
    finally:
        fmu.freeInstance()
        if unzip_dir is None:
            shutil.rmtree(tmp, ignore_errors=True)
    return seconds, rows, out_names


def bench_fmu(model_path: str | os.PathLike[str], inputs: Mapping[str, float] | None = None, t_end: float = 1.0,
              step: float = 0.001, accuracy: float = 1e-6, repeat: int = 3,
              fmu_path: str | os.PathLike[str] | None = None) -> FmuBenchmark:
    """Times the model's FMU at a ``step`` communication step (best of
    ``repeat``, fmpy loop with preallocated buffers, constant ``inputs`` by
    actuator name) and ``Model.simulate`` over the same ``t_end`` with the
    same constant controls, reporting every ``step`` and every 0.01 s."""
    import numpy as np

    from .model import Model

    model = Model.from_osim(str(model_path))
    values = dict(inputs or {})
    unknown = [n for n in values if n not in model.actuator_names]
    if unknown:
        raise KeyError(f"{model_path}: no actuator(s) {', '.join(unknown)}")
    controls = {n: np.full(2, float(values.get(n, 0.0))) for n in model.actuator_names}
    with tempfile.TemporaryDirectory() as d:
        path = Path(fmu_path) if fmu_path is not None else build_fmu(model_path, Path(d) / "plant.fmu")
        from fmpy import extract, read_model_description

        by_actuator = input_variables(read_model_description(str(path)))
        fmu_inputs = {by_actuator[n]: float(values.get(n, 0.0)) for n in model.actuator_names}
        unzip = extract(str(path), os.path.join(d, "unzipped"))
        best_fmu = min(run_fmu_loop(path, fmu_inputs, t_end, step, accuracy, unzip_dir=unzip)[0] for _ in range(repeat))
    table = (np.array([0.0, t_end]), controls)

    def best_sim(report: float) -> float:
        times = []
        for _ in range(repeat):
            r = model.simulate(table, t_end, accuracy=accuracy, report_interval=report)
            times.append(r.wall_time if r.wall_time is not None else math.inf)
        return min(times)

    return FmuBenchmark(model=str(model_path), t_end=t_end, step=step, accuracy=accuracy, fmu_seconds=best_fmu,
                        simulate_seconds=best_sim(step), simulate_seconds_coarse=best_sim(0.01),
                        n_steps=int(round(t_end / step)))
