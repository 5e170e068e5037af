"""Forward-simulation cases shared by the OpenSim comparison tests.

Each case: a bundled model, a controls source, and the run length. Time-varying
inputs are sampled at 100 Hz (musco and OpenSim both interpolate linearly
between samples).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

MODELS = Path(__file__).resolve().parents[1] / "models"
DATA = Path(__file__).resolve().parent / "data"

T_END = 1.0
SAMPLE_RATE = 100.0  # Hz


def sample_times(t_end: float = T_END, rate: float = SAMPLE_RATE) -> np.ndarray:
    return np.arange(int(round(t_end * rate)) + 1) / rate


def sinusoids(names: list[str], mean: float, amplitude: float, f0: float = 1.0, df: float = 0.25,
              phase: float = 0.7) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """u_i(t) = mean + amplitude * sin(2*pi*(f0 + i*df)*t + i*phase), sampled at 100 Hz."""
    t = sample_times()
    cols = {n: mean + amplitude * np.sin(2 * np.pi * (f0 + i * df) * t + i * phase) for i, n in enumerate(names)}
    return t, cols


@dataclass(frozen=True)
class Case:
    id: str
    model: Path
    controls: Any  # a controls source (path, or (times, {name: values}))
    t_end: float = T_END
    report_interval: float = 0.01


def cases() -> list[Case]:
    return [
        Case("arm26", MODELS / "Arm26" / "arm26.osim", MODELS / "Arm26" / "arm26_controls.sto"),
        Case("tug_of_war_thelen", MODELS / "Tug_of_War" / "Tug_of_War.osim",
             sinusoids(["muscle1", "muscle2"], 0.5, 0.4, f0=1.5, df=0.5, phase=np.pi)),
        Case("tug_of_war_millard", MODELS / "Tug_of_War" / "Tug_of_War_Millard.osim",
             sinusoids(["RightMuscle", "LeftMuscle"], 0.5, 0.4, f0=1.5, df=0.5, phase=np.pi)),
        Case("double_pendulum", MODELS / "DoublePendulum" / "double_pendulum.osim",
             sinusoids(["Torq1", "Torq2"], 0.0, 2.0, f0=1.0, df=0.5, phase=1.0)),
        # Locked and prescribed coordinates (q2 of the double pendulum).
        Case("double_pendulum_locked", DATA / "double_pendulum_locked.osim",
             sinusoids(["Torq1", "Torq2"], 0.0, 2.0, f0=1.0, df=0.5, phase=1.0)),
        Case("double_pendulum_prescribed", DATA / "double_pendulum_prescribed.osim",
             sinusoids(["Torq1", "Torq2"], 0.0, 2.0, f0=1.0, df=0.5, phase=1.0)),
        Case("leg6dof9musc", MODELS / "Leg6Dof9Musc" / "leg6dof9musc.osim",
             sinusoids(["bifemlh_r", "bifemsh_r", "glut_max2_r", "psoas_r", "rect_fem_r", "vas_int_r",
                        "med_gas_r", "soleus_r", "tib_ant_r"], 0.2, 0.15)),
    ]


CASES = {c.id: c for c in cases()}
