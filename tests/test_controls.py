"""Controls tables: sources, validation, actuator order."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from musco import Controls, ControlsError, MissingControlWarning, StoFormatError, load_controls, read_sto, write_sto

ARM26_ACTUATORS = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"]


def test_bundled_file_in_actuator_order(models_dir: Path) -> None:
    c = load_controls(models_dir / "Arm26" / "arm26_controls.sto", ARM26_ACTUATORS)
    assert c.actuator_names == tuple(ARM26_ACTUATORS)
    assert c.times.tolist() == [0.0, 1.0]
    assert c.values.tolist() == [[0.1, 0.1, 0.1, 1.0, 1.0, 1.0]] * 2
    assert c.missing == ()
    assert "arm26_controls.sto" in c.source
    t, m = c.as_native()
    assert t.dtype == np.float64 and m.flags.c_contiguous and m.shape == (2, 6)


def test_columns_are_reordered() -> None:
    c = load_controls({"time": [0, 1], "b": [2, 3], "a": [0, 1]}, ["a", "b"])
    assert c.values.tolist() == [[0, 2], [1, 3]]


def test_pair_table_and_controls_sources(tmp_path: Path) -> None:
    t = np.linspace(0, 1, 5)
    pair = load_controls((t, {"a": t, "b": 2 * t}), ["a", "b"])
    np.testing.assert_array_equal(pair.column("b"), 2 * t)
    p = tmp_path / "c.sto"
    write_sto(p, t, ["a", "b"], pair.values)
    from_table = load_controls(read_sto(p), ["b", "a"])
    np.testing.assert_array_equal(from_table.values, pair.values[:, ::-1])
    assert load_controls(pair, ["a", "b"]) is pair
    reordered = load_controls(pair, ["b", "a"])
    np.testing.assert_array_equal(reordered.values, pair.values[:, ::-1])


def test_none_is_all_zero_without_warning() -> None:
    c = load_controls(None, ["a", "b"])
    assert c.values.shape[1] == 2 and not c.values.any()


def test_missing_actuator_gets_zero_and_warning() -> None:
    with pytest.warns(MissingControlWarning, match=r"'TRIlat', 'BRA'.*control is 0"):
        c = load_controls({"time": [0, 1], "TRIlong": [1, 1], "TRImed": [1, 1], "BIClong": [1, 1],
                           "BICshort": [1, 1]}, ARM26_ACTUATORS)
    assert c.missing == ("TRIlat", "BRA")
    assert not c.column("TRIlat").any() and not c.column("BRA").any()


def test_unknown_column_names_column_and_file(tmp_path: Path) -> None:
    p = tmp_path / "ctrl.sto"
    write_sto(p, [0.0, 1.0], {"BIClong": [1, 1], "biceps": [1, 1]})
    with pytest.raises(ControlsError, match=r"ctrl\.sto: column 'biceps' is not an actuator") as ei:
        load_controls(p, ARM26_ACTUATORS)
    assert isinstance(ei.value, ValueError)


def test_actuator_paths_accepted_and_duplicates_rejected() -> None:
    c = load_controls({"time": [0, 1], "/forceset/a": [1, 2]}, ["a"])
    assert c.values[:, 0].tolist() == [1, 2]
    with pytest.raises(ControlsError, match="both set actuator 'a'"):
        load_controls({"time": [0, 1], "/forceset/a": [1, 2], "a": [1, 2]}, ["a"])


@pytest.mark.parametrize(
    ("source", "match"),
    [
        ({"time": [0, 1, 1], "a": [0, 0, 0]}, r"strictly increasing.*row 3"),
        ({"time": [0, 2, 1], "a": [0, 0, 0]}, r"strictly increasing"),
        ({"time": [0, np.inf], "a": [0, 0]}, r"time at row 2.*not finite"),
        ({"time": [0, 1], "a": [0, np.nan]}, r"column 'a' at row 2 \(t=1.0\).*not finite"),
        ({"time": [0, 1], "a": [0, 1, 2]}, r"column 'a' has \(3,\) values"),
        ({"time": [], "a": []}, r"non-empty"),
        ({"time": [[0, 1]], "a": [0, 1]}, r"1-D"),
        ({"a": [0, 1]}, r"no 'time'"),
        ({"time": ["x", "y"], "a": [0, 1]}, r"time is not numeric"),
        ({"time": [0, 1], "a": ["x", "y"]}, r"column 'a' is not numeric"),
        (([0, 1], [1, 2]), r"expected \(times"),
        (([0, 1], {"time": [0, 1]}), r"'time' given both"),
        (42, r"cannot use a int"),
    ],
)
def test_invalid_tables(source: object, match: str) -> None:
    with pytest.raises(ControlsError, match=match):
        load_controls(source, ["a"])  # type: ignore[arg-type]


def test_unreadable_file_is_sto_error(tmp_path: Path) -> None:
    with pytest.raises(StoFormatError, match="not found"):
        load_controls(tmp_path / "missing.sto", ["a"])


def test_single_row_and_scalar_columns() -> None:
    c = load_controls({"time": [0.25], "a": [0.5]}, ["a"])
    assert c.times.tolist() == [0.25, 1.25] and c.values[:, 0].tolist() == [0.5, 0.5]
    s = load_controls({"time": [0, 1, 2], "a": 0.3}, ["a"])
    assert s.values[:, 0].tolist() == [0.3, 0.3, 0.3]


def test_interpolation_held_outside() -> None:
    c = load_controls({"time": [1.0, 2.0], "a": [0.0, 1.0], "b": [2.0, 2.0]}, ["a", "b"])
    np.testing.assert_allclose(c.at([0.0, 1.0, 1.25, 2.0, 5.0])[:, 0], [0.0, 0.0, 0.25, 1.0, 1.0])
    assert c.at(1.5).tolist() == [0.5, 2.0]
    assert isinstance(c, Controls)
