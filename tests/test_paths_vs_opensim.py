"""Muscle path lengths and moment arms: musco against OpenSim 4.6.

For arm26 and leg6dof9musc, every muscle, at

* a sweep of each independent coordinate over its range (21 points, the others
  at their defaults), and
* 30 random poses with every coordinate drawn uniformly from its range,

with coupler-dependent coordinates (the patella) set from their constraint
function. Poses within 1e-3 of a ConditionalPathPoint's range end are left out
(the path changes there and a last-bit difference would pick the other side).

Tolerances: length 1e-6 m (1e-5 m for muscles with wrap objects), moment arm
1e-6 m (1e-5 m with wrap objects), against ``Muscle::getLength`` and
``Muscle::computeMomentArm``. Note OpenSim's moment arm of a wrapping path is
computed from the path's force directions, which for arm26's ellipsoid wraps is
not -dL/dq (up to 1.4e-2 m apart for TRIlong); musco must match OpenSim's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.native, pytest.mark.opensim]

MODELS = {"arm26": "Arm26/arm26.osim", "leg6dof9musc": "Leg6Dof9Musc/leg6dof9musc.osim"}
N_SWEEP = 21
N_RANDOM = 30
LENGTH_TOL = {False: 1e-6, True: 1e-5}  # by "has wrap objects"
ARM_TOL = {False: 1e-6, True: 1e-5}


def poses(po) -> np.ndarray:  # type: ignore[no-untyped-def]
    names = po.coordinate_names
    ranges = po.ranges()
    bounds = po.conditional_bounds()
    free = [c for c in names if c not in po.dependent_coordinates]

    def ok(q: np.ndarray) -> bool:
        return all(abs(q[names.index(c)] - b) > 1e-3 for c, bs in bounds.items() for b in bs)

    out = []
    for c in free:
        lo, hi = ranges[c]
        for x in np.linspace(lo, hi, N_SWEEP):
            q = po.default_q()
            q[names.index(c)] = x
            out.append(po.couple(q))
    rng = np.random.default_rng(20240607)
    for _ in range(N_RANDOM):
        q = po.default_q()
        for c in free:
            lo, hi = ranges[c]
            q[names.index(c)] = rng.uniform(lo, hi)
        out.append(po.couple(q))
    return np.array([q for q in out if ok(q)])


@pytest.fixture(scope="module", params=list(MODELS))
def setup(request: pytest.FixtureRequest, models_dir: Path):  # type: ignore[no-untyped-def]
    import musco
    from musco.oracle import PathOracle

    path = models_dir / MODELS[request.param]
    po = PathOracle(path)
    model = musco.Model.from_osim(path)
    qs = poses(po)
    lengths = np.empty((len(qs), len(po.muscle_names)))
    arms = np.empty((len(qs), len(po.muscle_names), len(po.coordinate_names)))
    for k, q in enumerate(qs):
        ln, ar = po.evaluate(q)
        for i, m in enumerate(po.muscle_names):
            lengths[k, i] = ln[m]
            for j, c in enumerate(po.coordinate_names):
                arms[k, i, j] = ar[(m, c)]
    return request.param, po, model, qs, lengths, arms


def test_names_and_defaults(setup) -> None:  # type: ignore[no-untyped-def]
    _, po, model, *_ = setup
    assert model.muscle_names == po.muscle_names
    assert model.coordinate_names == po.coordinate_names
    np.testing.assert_allclose(model.default_q(), po.default_q(), rtol=0, atol=1e-12)


def test_muscle_lengths(setup) -> None:  # type: ignore[no-untyped-def]
    name, po, model, qs, lengths, _ = setup
    failures = []
    for i, m in enumerate(po.muscle_names):
        tol = LENGTH_TOL[po.has_wrapping(m)]
        ours = np.array([model.muscle_length(m, q) for q in qs])
        d = np.abs(ours - lengths[:, i])
        k = int(np.argmax(d))
        if d[k] > tol:
            failures.append(f"{m}: |dL| = {d[k]:.3g} m > {tol:g} at q = {np.round(qs[k], 4).tolist()} "
                            f"(musco {ours[k]:.9g}, OpenSim {lengths[k, i]:.9g}); {int((d > tol).sum())}/{len(qs)} poses")
    assert not failures, f"{name}: " + "; ".join(failures)


def test_moment_arms(setup) -> None:  # type: ignore[no-untyped-def]
    name, po, model, qs, _, arms = setup
    failures = []
    for i, m in enumerate(po.muscle_names):
        tol = ARM_TOL[po.has_wrapping(m)]
        for j, c in enumerate(po.coordinate_names):
            ours = np.array([model.moment_arm(m, c, q) for q in qs])
            d = np.abs(ours - arms[:, i, j])
            k = int(np.argmax(d))
            if d[k] > tol:
                failures.append(f"{m} about {c}: |dr| = {d[k]:.3g} > {tol:g} at q = {np.round(qs[k], 4).tolist()} "
                                f"(musco {ours[k]:.9g}, OpenSim {arms[k, i, j]:.9g}); "
                                f"{int((d > tol).sum())}/{len(qs)} poses")
    assert not failures, f"{name}: " + "; ".join(failures)
