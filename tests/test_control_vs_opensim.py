"""musco.control.StaticOptimizer against OpenSim 4.6's StaticOptimization
(AnalyzeTool) on arm26, where the two problems are the same.

OpenSim's StaticOptimization with ``use_muscle_physiology = false`` uses a
muscle force ``a·F0`` (no force–length–velocity, no passive fibre force,
tendon irrelevant), minimises ``Σa²`` within the muscles' control bounds, and
constrains the accelerations to the motion's. Its constraint is met by the
generalised forces ``τ = R·(a_OpenSim ∘ F0)`` (``R`` from
``Muscle.computeMomentArm``), so our QP with those ``τ``, ``F_active = F0``,
``F_passive = 0``, the same bounds and no reserves is the same problem: its
minimiser must be OpenSim's wherever OpenSim converged. The motion is chosen
so that three or four muscles (three distinct columns of ``R·diag(F0)``) are
strictly inside their bounds while only two coordinates constrain them, so
agreement tests optimality and not only the constraint.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.native, pytest.mark.opensim]


def test_static_optimizer_matches_opensim_static_optimization(models_dir: Path, tmp_path: Path) -> None:
    osim = pytest.importorskip("opensim")
    import musco
    from musco import control

    model_path = str(models_dir / "Arm26" / "arm26.osim")
    t = np.linspace(0.0, 0.3, 31)
    motion = {
        "r_shoulder_elev": np.degrees(0.5 + 0.4 * np.sin(4 * np.pi * t)),
        "r_elbow_flex": np.degrees(1.2 + 0.8 * np.sin(4 * np.pi * t + 0.5)),
    }
    musco.write_sto(tmp_path / "motion.mot", t, motion, in_degrees=True, name="motion")

    so = osim.StaticOptimization()
    so.setStartTime(0.0)
    so.setEndTime(0.3)
    so.setUseMusclePhysiology(False)
    so.setActivationExponent(2.0)
    so.setConvergenceCriterion(1e-10)
    so.setMaxIterations(2000)
    tool = osim.AnalyzeTool()
    tool.setName("so")
    tool.setModelFilename(model_path)
    tool.setCoordinatesFileName(str(tmp_path / "motion.mot"))
    tool.setLowpassCutoffFrequency(-1.0)
    tool.setInitialTime(0.05)
    tool.setFinalTime(0.24)
    tool.setOutputPrecision(16)
    tool.setResultsDir(str(tmp_path / "results"))
    tool.getAnalysisSet().cloneAndAppend(so)
    setup = tmp_path / "setup.xml"
    tool.printToXML(str(setup))
    assert osim.AnalyzeTool(str(setup)).run()
    result = musco.read_sto(tmp_path / "results" / "so_StaticOptimization_activation.sto")

    model = osim.Model(model_path)
    state = model.initSystem()
    muscles = [model.getMuscles().get(i) for i in range(model.getMuscles().getSize())]
    coordinates = [model.getCoordinateSet().get(i) for i in range(model.getCoordinateSet().getSize())]
    f0 = np.array([m.getMaxIsometricForce() for m in muscles])
    lo = np.array([m.getMinControl() for m in muscles])
    hi = np.array([m.getMaxControl() for m in muscles])
    opensim_a = np.column_stack([result[m.getName()] for m in muscles])
    optimizer = control.StaticOptimizer(
        len(coordinates), len(muscles), reserve_optimal_force=None, activation_min=lo, activation_max=hi, tolerance=1e-10
    )
    assert len(result.time) >= 15
    redundant = 0
    for k, time in enumerate(result.time):
        for c in coordinates:
            c.setValue(state, np.radians(np.interp(time, t, motion[c.getName()])), False)
        model.realizePosition(state)
        r = np.array([[m.computeMomentArm(state, c) for m in muscles] for c in coordinates])
        a_os = opensim_a[k]
        tau = r @ (a_os * f0)
        res = optimizer.solve(tau, r, f0, np.zeros(len(muscles)))
        assert res.status == "Solved", (time, res.status)
        np.testing.assert_allclose(res.activations, a_os, rtol=0, atol=1e-7, err_msg=f"t = {time}")
        # Same problem, so neither optimum can be cheaper than the other.
        assert res.cost == pytest.approx(float(np.sum(a_os**2)), rel=1e-7)
        free = (a_os > lo + 1e-6) & (a_os < hi - 1e-6)
        distinct_free = {tuple(np.round(r[:, i] * f0[i], 9)) for i in np.flatnonzero(free)}
        redundant += len(distinct_free) > len(coordinates)
    assert redundant >= len(result.time) // 2, "the motion must leave the optimiser a choice"
