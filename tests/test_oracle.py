"""The OpenSim oracle itself, and the OpenSim behaviour musco has to reproduce."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from _cases import CASES

from musco._timegrid import report_times

pytestmark = pytest.mark.opensim

TUG = "Tug_of_War/Tug_of_War.osim"
TUG_MILLARD = "Tug_of_War/Tug_of_War_Millard.osim"


def _const(values: dict[str, float], t_end: float = 1.0) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    return np.array([0.0, t_end]), {k: np.full(2, v) for k, v in values.items()}


def test_report_times_and_state_names(models_dir: Path) -> None:
    import opensim

    from musco.oracle import simulate

    r = simulate(models_dir / TUG, _const({"muscle1": 0.5, "muscle2": 0.2}), 0.3, accuracy=1e-6,
                 report_interval=0.025, t_start=0.1)
    np.testing.assert_array_equal(r.time, report_times(0.1, 0.3, 0.025))
    assert r.time[0] == 0.1 and r.time[-1] == 0.3
    m = opensim.Model(str(models_dir / TUG))
    m.initSystem()
    names = m.getStateVariableNames()
    assert r.names == [names.get(i) for i in range(names.getSize())]
    assert r.states.shape == (len(r.time), len(r.names))
    assert r.wall_integrate > 0 and r.wall_total >= r.wall_integrate
    assert np.all(np.isfinite(r.states))


def test_controls_held_outside_the_table(models_dir: Path) -> None:
    """OpenSim's PiecewiseLinearFunction extrapolates; the oracle pads it so that controls
    are held at the end values (as musco does)."""
    from musco.oracle import simulate

    ramp = (np.array([0.0, 0.2]), {"muscle1": np.array([0.2, 0.8]), "muscle2": np.array([0.6, 0.1])})
    held = (np.array([0.0, 0.2, 1.0]), {"muscle1": np.array([0.2, 0.8, 0.8]), "muscle2": np.array([0.6, 0.1, 0.1])})
    a = simulate(models_dir / TUG, ramp, 0.6, accuracy=1e-7)
    b = simulate(models_dir / TUG, held, 0.6, accuracy=1e-7)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-12)
    # extrapolating the ramp would drive muscle1's excitation to 2.6 by t = 0.6
    assert a["muscle1/activation"][-1] < 0.81


def test_controls_are_not_clamped(models_dir: Path) -> None:
    """Excitations outside [min_control, max_control] = [0.01, 1] are used as they are."""
    from musco.oracle import simulate

    high = simulate(models_dir / TUG, _const({"muscle1": 1.5, "muscle2": 0.2}), 0.5, accuracy=1e-7)
    assert high["muscle1/activation"][-1] > 1.2  # activation state drifts past 1
    zero = simulate(models_dir / TUG, _const({"muscle1": 0.5, "muscle2": 0.0}), 0.5, accuracy=1e-7)
    low = simulate(models_dir / TUG, _const({"muscle1": 0.5, "muscle2": 0.01}), 0.5, accuracy=1e-7)
    assert zero["muscle2/activation"][-1] < 0.0  # ... and below 0 for u = 0
    assert np.abs(zero["block_tz"] - low["block_tz"]).max() > 1e-7


def test_equilibrium_starts_from_default_activation(models_dir: Path) -> None:
    import opensim

    from musco.oracle import simulate

    path = models_dir / TUG_MILLARD
    r = simulate(path, _const({"RightMuscle": 0.3, "LeftMuscle": 0.3}), 0.05, accuracy=1e-7)
    m = opensim.Model(str(path))
    s = m.initSystem()
    for name in ("RightMuscle", "LeftMuscle"):
        mu = opensim.Millard2012EquilibriumMuscle.safeDownCast(m.getMuscles().get(name))
        assert r[f"{name}/activation"][0] == pytest.approx(mu.getDefaultActivation(), abs=0)
        # the fibre length was solved for (equilibrateMuscles), not taken from the file
        assert r[f"{name}/fiber_length"][0] != pytest.approx(mu.getDefaultFiberLength(), rel=1e-6)
    m.equilibrateMuscles(s)
    for name in ("RightMuscle", "LeftMuscle"):
        mu = m.getMuscles().get(name)
        assert r[f"{name}/fiber_length"][0] == pytest.approx(mu.getFiberLength(s), rel=1e-12)


def test_nan_states_raise(models_dir: Path) -> None:
    from musco.oracle import OracleError, simulate

    ctrl = _const({"BIClong": 1, "BICshort": 1, "BRA": 1, "TRIlong": 0, "TRIlat": 0, "TRImed": 0})
    with pytest.raises(OracleError, match="non-finite") as ei:
        simulate(models_dir / "Arm26/arm26.osim", ctrl, 0.4, accuracy=1e-6, report_interval=0.02)
    partial = ei.value.result
    assert partial is not None and 0 < len(partial) < 21


def test_cache(models_dir: Path, tmp_path: Path) -> None:
    from musco.oracle import simulate_cached

    ctrl = _const({"muscle1": 0.5, "muscle2": 0.2})
    a = simulate_cached(models_dir / TUG, ctrl, 0.2, accuracy=1e-6, cache_dir=tmp_path)
    b = simulate_cached(models_dir / TUG, ctrl, 0.2, accuracy=1e-6, cache_dir=tmp_path)
    assert not a.cached and b.cached
    np.testing.assert_array_equal(a.states, b.states)
    assert a.names == b.names and b.wall_integrate == a.wall_integrate
    c = simulate_cached(models_dir / TUG, ctrl, 0.2, accuracy=1e-7, cache_dir=tmp_path)
    assert not c.cached
    assert len(list(tmp_path.glob("*.npz"))) == 2


def test_path_oracle(models_dir: Path) -> None:
    from musco.oracle import PathOracle, coordinate_motion_types

    po = PathOracle(models_dir / "Leg6Dof9Musc/leg6dof9musc.osim")
    assert po.dependent_coordinates == ["knee_angle_pat_r"]
    q = po.default_q()
    q[po.coordinate_names.index("knee_angle_r")] = -1.0
    q = po.couple(q)
    assert q[po.coordinate_names.index("knee_angle_pat_r")] == pytest.approx(-1.0)
    assert coordinate_motion_types(models_dir / "Leg6Dof9Musc/leg6dof9musc.osim")["pelvis_tx"] == "translational"
    # no wrapping, fixed points: the moment arm is -dL/dq
    arm = PathOracle(models_dir / "Arm26/arm26.osim")
    q0 = arm.default_q()
    i = arm.coordinate_names.index("r_elbow_flex")
    h = 1e-6
    qp, qm = q0.copy(), q0.copy()
    qp[i] += h
    qm[i] -= h
    fd = -(arm.muscle_length("BICshort", qp) - arm.muscle_length("BICshort", qm)) / (2 * h)
    assert arm.moment_arm("BICshort", "r_elbow_flex", q0) == pytest.approx(fd, abs=1e-8)
    assert not arm.has_wrapping("BICshort") and arm.has_wrapping("TRIlong")


@pytest.mark.slow
@pytest.mark.parametrize("case_id", list(CASES))
def test_reference_is_converged(case_id: str, oracle_cache: Path) -> None:
    """The 1e-10 references of test_forward_vs_opensim agree with OpenSim at 1e-8 to a small
    fraction of the tolerances musco is held to (0.01 deg, 1e-5 m, 1e-4 relative)."""
    from musco.oracle import coordinate_motion_types, simulate_cached

    case = CASES[case_id]
    ref = simulate_cached(case.model, case.controls, case.t_end, accuracy=1e-10,
                          report_interval=case.report_interval, cache_dir=oracle_cache)
    loose = simulate_cached(case.model, case.controls, case.t_end, accuracy=1e-8,
                            report_interval=case.report_interval, cache_dir=oracle_cache)
    for coord, kind in coordinate_motion_types(case.model).items():
        d = np.abs(ref[coord] - loose[coord]).max()
        assert d < (1e-6 if kind == "translational" else np.radians(0.001)), coord
    for name in ref.names:
        if name.endswith("/fiber_length"):
            assert (np.abs(ref[name] - loose[name]) / ref[name]).max() < 1e-5, name
