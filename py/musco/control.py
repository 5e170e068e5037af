"""Controllers for closed-loop co-simulation (the Rust crate ``musco-control``).

Each controller is called once per communication step, owns its workspaces
(allocated once) and takes and returns NumPy float64 arrays:

* :class:`Pid` — ``u = clamp(kp·e + I + D)`` with the derivative taken of the
  measurement through a first-order filter, and anti-windup by clamping or
  back-calculation; ``pid.step(dt, setpoint, measurement) -> float``.
* :class:`DelayLine` — ``y(t) = x(t − Δ)`` with ``Δ`` a whole number of
  communication steps (exact on that grid; anything else raises).
* :class:`StretchReflex` — per muscle
  ``e = clamp(e_ff + kp·(l_mtc_ref − l_ce(t−Δ) − tendon_length) − kd·v_ce(t−Δ),
  excitation_min, excitation_max)``, Δ = 25 ms by default.
* :class:`MuscleGainMatrix` — a constant map from generalised forces to
  excitations: each coordinate's force split among its agonists with the
  least Σe² at reference moment arms and maximum isometric forces.
* :class:`StaticOptimizer` — activations of least ``Σa² + Σ(r/r_opt)²`` with
  ``R·(a∘F_active + F_passive) + r = τ`` and ``a_min ≤ a ≤ a_max`` (Clarabel QP
  built once); :meth:`StaticOptimizer.solve` returns a
  :class:`StaticOptimizationResult` whose ``status`` says how it ended
  (``"Solved"``, ``"SolvedWithReserves"``, ``"Infeasible"``, ``"MaxIterations"``, …).

Bad settings or arguments raise :class:`ControlError` (a :class:`ValueError`)
whose ``argument`` attribute names the offending argument.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "ControlError",
    "DelayLine",
    "MuscleGainMatrix",
    "Pid",
    "StaticOptimizationResult",
    "StaticOptimizer",
    "StretchReflex",
]

try:
    from ._native import (  # type: ignore[import-not-found]
        ControlError,
        DelayLine,
        MuscleGainMatrix,
        Pid,
        StaticOptimizationResult,
        StaticOptimizer,
        StretchReflex,
    )
except ImportError as _error:  # pragma: no cover - exercised only without the native module
    _reason = str(_error)

    class ControlError(ValueError):  # type: ignore[no-redef]
        """Invalid controller setting or argument (stand-in without the native module)."""

        argument: str | None = None

    def _unavailable(name: str) -> Any:
        class _Missing:
            def __init__(self, *args: Any, **kwargs: Any) -> None:
                raise ImportError(f"musco.control.{name} needs musco's native engine (musco._native): {_reason}")

        _Missing.__name__ = _Missing.__qualname__ = name
        return _Missing

    DelayLine = _unavailable("DelayLine")  # type: ignore[misc]
    MuscleGainMatrix = _unavailable("MuscleGainMatrix")  # type: ignore[misc]
    Pid = _unavailable("Pid")  # type: ignore[misc]
    StaticOptimizationResult = _unavailable("StaticOptimizationResult")  # type: ignore[misc]
    StaticOptimizer = _unavailable("StaticOptimizer")  # type: ignore[misc]
    StretchReflex = _unavailable("StretchReflex")  # type: ignore[misc]
