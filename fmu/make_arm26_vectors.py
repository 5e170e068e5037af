"""Writes the arm26 test vectors of the FMU (``arm26_in.csv``, ``arm26_out.csv``).

Input: flexion (BIClong, BICshort, BRA at 1.0; triceps at 0.1) for 0.5 s, then
extension (triceps at 1.0; flexors at 0.1) until 1 s. Output: every output of
the FMU every 10 ms, from ``fmpy.simulate_fmu`` with a 10 ms communication step
at the default accuracy 1e-6. ``tests/test_fmu.py`` checks that the FMU still
reproduces them. Run from the repository root: ``python fmu/make_arm26_vectors.py``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MODEL = HERE.parent / "models" / "Arm26" / "arm26.osim"
FLEXORS = ("BIClong", "BICshort", "BRA")
TRICEPS = ("TRIlong", "TRIlat", "TRImed")


def input_signals() -> np.ndarray:
    names = [f"excitation.{m}" for m in TRICEPS + FLEXORS]
    flex = [0.1] * 3 + [1.0] * 3
    ext = [1.0] * 3 + [0.1] * 3
    rows = [(0.0, *flex), (0.5, *flex), (0.5, *ext), (1.0, *ext)]
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


def simulate(fmu: str | Path, signals: np.ndarray) -> np.ndarray:
    import fmpy

    return fmpy.simulate_fmu(str(fmu), input=signals, start_time=0.0, stop_time=1.0, output_interval=0.01)


def main() -> None:
    import musco
    from fmpy.util import write_csv

    signals = input_signals()
    with tempfile.TemporaryDirectory() as d:
        fmu = musco.build_fmu(MODEL, Path(d) / "arm26.fmu")
        result = simulate(fmu, signals)
    write_csv(str(HERE / "arm26_in.csv"), signals)
    write_csv(str(HERE / "arm26_out.csv"), result)
    print(f"{HERE / 'arm26_in.csv'}: {len(signals)} rows; {HERE / 'arm26_out.csv'}: {len(result)} rows x "
          f"{len(result.dtype.names) - 1} outputs")


if __name__ == "__main__":
    main()
