"""OpenSim Storage (.sto/.mot) reading and writing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from musco import StoFormatError, StoTable, read_sto, write_sto

STATE_LABELS = [
    "/jointset/r_shoulder/r_shoulder_elev/value",
    "/jointset/r_shoulder/r_shoulder_elev/speed",
    "/forceset/BIClong/activation",
    "/forceset/BIClong/fiber_length",
]


def _sample(n: int = 17, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(1e-4, 0.02, n))
    t[0] = 0.0
    data = rng.normal(size=(n, len(STATE_LABELS))) * np.array([1.0, 10.0, 1e-3, 1e5])
    if n > 5:
        data[3, 1] = 0.1  # short repr
        data[4, 2] = 1e-300
        data[5, 0] = -0.0
    return t, data


def test_round_trip_is_exact(tmp_path: Path) -> None:
    t, data = _sample()
    p = tmp_path / "states.sto"
    write_sto(p, t, STATE_LABELS, data, name="arm26", metadata={"comment": "musco test"})
    table = read_sto(p)
    assert table.name == "arm26"
    assert table.labels == STATE_LABELS
    assert table.in_degrees is False
    assert table.metadata["comment"] == "musco test"
    np.testing.assert_array_equal(table.time, t)
    np.testing.assert_array_equal(table.data, data)  # bit for bit
    np.testing.assert_array_equal(table["/forceset/BIClong/activation"], data[:, 2])
    np.testing.assert_array_equal(table["time"], t)


def test_header_is_opensim_storage_version_1(tmp_path: Path) -> None:
    t, data = _sample(3)
    p = tmp_path / "s.sto"
    write_sto(p, t, STATE_LABELS, data, name="states")
    lines = p.read_text().split("\n")
    assert lines[:6] == ["states", "version=1", "nRows=3", f"nColumns={len(STATE_LABELS) + 1}",
                         "inDegrees=no", "endheader"]
    assert lines[6] == "\t".join(["time", *STATE_LABELS])
    assert len(lines[7].split("\t")) == len(STATE_LABELS) + 1
    assert lines[-1] == "" and lines[-2] != ""  # newline-terminated, no blank line after data


def test_mapping_form_and_table_write(tmp_path: Path) -> None:
    p = tmp_path / "c.mot"
    write_sto(p, [0.0, 0.5], {"a": [1, 2], "b": [3, 4]}, in_degrees=True)
    table = read_sto(p)
    assert table.in_degrees is True
    assert table.to_dict()["b"].tolist() == [3.0, 4.0]
    q = tmp_path / "d.sto"
    table.write(q)
    again = read_sto(q)
    assert again.labels == ["a", "b"] and again.in_degrees


@pytest.mark.opensim
def test_opensim_reads_our_files(tmp_path: Path) -> None:
    import opensim

    t, data = _sample()
    p = tmp_path / "states.sto"
    write_sto(p, t, STATE_LABELS, data, name="arm26")

    tst = opensim.TimeSeriesTable(str(p))
    assert tst.getNumRows() == len(t)
    assert list(tst.getColumnLabels()) == STATE_LABELS
    assert tst.getTableMetaDataAsString("inDegrees") == "no"
    np.testing.assert_array_equal(np.array(tst.getIndependentColumn()), t)
    np.testing.assert_array_equal(tst.getMatrix().to_numpy(), data)

    sto = opensim.Storage(str(p))
    assert sto.getSize() == len(t)
    labels = sto.getColumnLabels()
    assert [labels.get(i) for i in range(labels.getSize())] == ["time", *STATE_LABELS]
    assert sto.getName() == "arm26"
    assert not sto.isInDegrees()
    times = opensim.ArrayDouble()
    sto.getTimeColumn(times)
    np.testing.assert_array_equal([times.get(i) for i in range(times.getSize())], t)
    for j, label in enumerate(STATE_LABELS):
        col = opensim.ArrayDouble()
        sto.getDataColumn(label, col)
        np.testing.assert_array_equal([col.get(i) for i in range(col.getSize())], data[:, j])


@pytest.mark.opensim
def test_we_read_opensim_files(tmp_path: Path) -> None:
    import opensim

    t, data = _sample(6)
    # version 3, written by STOFileAdapter
    table = opensim.TimeSeriesTable()
    table.setColumnLabels(STATE_LABELS)
    for i in range(len(t)):
        row = opensim.RowVector(len(STATE_LABELS), 0.0)
        for j in range(len(STATE_LABELS)):
            row[j] = float(data[i, j])
        table.appendRow(float(t[i]), row)
    table.addTableMetaDataString("inDegrees", "no")
    p3 = tmp_path / "v3.sto"
    opensim.STOFileAdapter.write(table, str(p3))
    ours = read_sto(p3)
    assert ours.labels == STATE_LABELS
    np.testing.assert_allclose(ours.time, t, rtol=2e-16, atol=0)  # OpenSim writes 16 digits
    np.testing.assert_allclose(ours.data, data, rtol=2e-15, atol=0)

    # version 1, written by the legacy Storage (8 decimals)
    sto = opensim.Storage(str(p3))
    sto.setName("legacy")
    sto.printResult(sto, "v1", str(tmp_path), -1, ".sto")
    p1 = tmp_path / "v1.sto"
    legacy = read_sto(p1)
    assert legacy.name == "legacy"
    assert legacy.labels == STATE_LABELS
    np.testing.assert_allclose(legacy.data, data, rtol=0, atol=1e-8 * np.abs(data).max() + 5e-9)


def test_bundled_controls(models_dir: Path) -> None:
    table = read_sto(models_dir / "Arm26" / "arm26_controls.sto")
    assert table.time.tolist() == [0.0, 1.0]
    assert {lab: table[lab][0] for lab in table.labels} == {
        "TRIlong": 0.1, "TRIlat": 0.1, "TRImed": 0.1, "BIClong": 1.0, "BICshort": 1.0, "BRA": 1.0,
    }


def test_legacy_and_crlf_files(tmp_path: Path) -> None:
    p = tmp_path / "legacy.mot"
    p.write_bytes(b"walk\r\nnRows=2\r\nnColumns=3\r\ninDegrees=yes\r\nendheader\r\n"
                  b"time   hip   knee\r\n0.0  1.5 -2\r\n0.01 1.6e0 -2.5\r\n")
    table = read_sto(p)
    assert table.name == "walk" and table.in_degrees
    assert table.labels == ["hip", "knee"]
    assert table.data.tolist() == [[1.5, -2.0], [1.6, -2.5]]


# ------------------------------------------------------------------ errors


def _write(tmp_path: Path, text: str, name: str = "bad.sto") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_error_names_file_line_and_column(tmp_path: Path) -> None:
    p = _write(tmp_path, "x\nversion=1\nnRows=2\nnColumns=3\nendheader\ntime\ta\tb\n0\t1\t2\n0.1\t1\tabc\n")
    with pytest.raises(StoFormatError) as ei:
        read_sto(p)
    e = ei.value
    assert (e.path, e.line, e.column) == (str(p), 8, 3)
    assert str(p) in str(e) and "line 8" in str(e) and "column 3" in str(e) and "'b'" in str(e)


def test_error_wrong_number_of_values(tmp_path: Path) -> None:
    p = _write(tmp_path, "endheader\ntime\ta\tb\n0\t1\t2\n0.1\t1\n")
    with pytest.raises(StoFormatError, match=r"line 4.*expected 3 values.*found 2") as ei:
        read_sto(p)
    assert ei.value.column == 3


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        ("version=1\ntime\ta\n0\t1\n", "endheader"),
        ("endheader\n", "no column labels"),
        ("endheader\nt\ta\n0\t1\n", "first column label must be 'time'"),
        ("endheader\ntime\ta\ta\n0\t1\t2\n", "duplicate column label 'a'"),
        ("DataType=Vec3\nendheader\ntime\ta\n0\t1,2,3\n", "DataType=Vec3"),
        ("nRows=abc\nendheader\ntime\ta\n0\t1\n", "not an integer"),
    ],
)
def test_read_errors(tmp_path: Path, text: str, match: str) -> None:
    p = _write(tmp_path, text)
    with pytest.raises(StoFormatError, match=match) as ei:
        read_sto(p)
    assert str(p) in str(ei.value)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(StoFormatError, match="not found") as ei:
        read_sto(tmp_path / "nope.sto")
    assert "nope.sto" in str(ei.value)
    assert isinstance(ei.value, ValueError)


def test_declared_rows_mismatch_warns(tmp_path: Path) -> None:
    p = _write(tmp_path, "nRows=5\nnColumns=2\nendheader\ntime\ta\n0\t1\n")
    with pytest.warns(UserWarning, match="nRows=5 but 1"):
        read_sto(p)


@pytest.mark.parametrize(
    ("time", "labels", "match"),
    [
        ([0.0, 0.0], ["a"], "strictly increasing"),
        ([0.1, 0.0], ["a"], "strictly increasing"),
        ([0.0, np.nan], ["a"], "not finite"),
        ([0.0, 1.0], ["a b"], "whitespace"),
        ([0.0, 1.0], ["time"], "duplicate"),
        ([0.0, 1.0], [""], "empty"),
    ],
)
def test_write_errors(tmp_path: Path, time: list[float], labels: list[str], match: str) -> None:
    with pytest.raises(StoFormatError, match=match):
        write_sto(tmp_path / "w.sto", time, labels, np.zeros((2, 1)))


def test_write_shape_error(tmp_path: Path) -> None:
    with pytest.raises(StoFormatError, match="shape"):
        write_sto(tmp_path / "w.sto", [0.0, 1.0], ["a", "b"], np.zeros((2, 3)))
    with pytest.raises(ValueError):
        StoTable(np.zeros(2), ["a"], np.zeros((3, 1)))


def test_nonfinite_values_round_trip(tmp_path: Path) -> None:
    p = tmp_path / "nan.sto"
    write_sto(p, [0.0, 1.0], ["a"], np.array([[np.nan], [-np.inf]]))
    table = read_sto(p)
    assert np.isnan(table.data[0, 0]) and table.data[1, 0] == -np.inf
