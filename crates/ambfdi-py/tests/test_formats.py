"""Record formats against their reference implementations: files written by scipy (MAT v5),
h5py (HDF5, and a MATLAB v7.3-style file) and pyarrow (Parquet) are read by the CLI and give the
same diagnosis as the CSV record; files written by `ambfdi simulate --out` are read back by those
libraries with the CSV's values."""

import h5py
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import scipy.io

from conftest import cli, cli_json


@pytest.fixture(scope="module")
def columns(record_csv):
    names = record_csv.read_text().splitlines()[0].split(",")
    data = np.loadtxt(record_csv, delimiter=",", skiprows=1)
    return names, data


@pytest.fixture(scope="module")
def reference(detector_file, record_csv):
    return cli_json("detect", "--detector", detector_file, "--data", record_csv)


def detect(detector_file, path):
    return cli_json("detect", "--detector", detector_file, "--data", path)


def same_diagnosis(got, want):
    assert got["status"] == want["status"]
    assert got["faults"] == want["faults"]
    assert got["passive"] == want["passive"]


def write_v73(path, variables):
    """A MATLAB v7.3-style file: a 512-byte user block, then HDF5 with MATLAB_class attributes
    and MATLAB's column-major arrays stored transposed (an N x 1 vector is HDF5 shape (1, N))."""
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, v in variables.items():
            if isinstance(v, list):  # a cell array of char arrays
                refs = []
                g = f.require_group("#refs#")
                for i, s in enumerate(v):
                    d = g.create_dataset(f"n{i}", data=np.array([[ord(c)] for c in s], np.uint16))
                    d.attrs["MATLAB_class"] = np.bytes_("char")
                    refs.append(d.ref)
                ds = f.create_dataset(name, data=np.array([refs], dtype=h5py.ref_dtype).T)
                ds.attrs["MATLAB_class"] = np.bytes_("cell")
            else:
                ds = f.create_dataset(name, data=np.asarray(v).T)
                ds.attrs["MATLAB_class"] = np.bytes_("double")
    with open(path, "r+b") as f:
        head = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created by: a test"
        f.write(head.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02IM")


def test_scipy_mat_v5_one_variable_per_channel(detector_file, columns, reference, work):
    names, data = columns
    p = work / "vars.mat"
    scipy.io.savemat(p, {n: data[:, i].reshape(-1, 1) for i, n in enumerate(names)})
    same_diagnosis(detect(detector_file, p), reference)
    pz = work / "vars_z.mat"
    scipy.io.savemat(pz, {n: data[:, i] for i, n in enumerate(names)}, do_compression=True)
    same_diagnosis(detect(detector_file, pz), reference)


def test_scipy_mat_v5_matrix_with_a_cell_of_names(detector_file, columns, reference, work):
    names, data = columns
    p = work / "matrix.mat"
    cell = np.empty((1, len(names)), dtype=object)
    cell[0, :] = names
    scipy.io.savemat(p, {"data": data, "names": cell, "rate": 1e4})
    same_diagnosis(detect(detector_file, p), reference)
    # A char matrix of names, channels as rows.
    p2 = work / "matrix_rows.mat"
    scipy.io.savemat(p2, {"X": data.T.copy(), "X_names": np.array(names, dtype=object).reshape(-1, 1)})
    same_diagnosis(detect(detector_file, p2), reference)


def test_scipy_mat_v5_struct_of_channels(detector_file, columns, reference, work):
    names, data = columns
    p = work / "struct.mat"
    scipy.io.savemat(p, {"rec": {n: data[:, i] for i, n in enumerate(names)}})
    same_diagnosis(detect(detector_file, p), reference)


def test_scipy_mat_v5_int16_is_read_as_its_values(work):
    p = work / "int16.mat"
    t = np.arange(50) / 1e4
    scipy.io.savemat(p, {"t": t, "z1": np.arange(50, dtype=np.int16) - 25})
    out = cli_json("correlate", "--data", p, "--window", "0.005")
    assert out["labels"] == ["z1"] and out["rate_hz"] == pytest.approx(1e4)
    # E[z1^2] of the counts -25..24, unscaled.
    assert out["windows"][0]["R"][0][0] == pytest.approx(np.mean((np.arange(50) - 25.0) ** 2))


def test_h5py_one_dataset_per_channel(detector_file, columns, reference, work):
    names, data = columns
    p = work / "per_channel.h5"
    with h5py.File(p, "w") as f:
        for i, n in enumerate(names):
            f.create_dataset(n, data=data[:, i])
    same_diagnosis(detect(detector_file, p), reference)
    pz = work / "chunked.h5"
    with h5py.File(pz, "w") as f:
        for i, n in enumerate(names):
            f.create_dataset(n, data=data[:, i], chunks=(4096,), compression="gzip")
    same_diagnosis(detect(detector_file, pz), reference)


def test_h5py_matrix_with_names_attribute(detector_file, columns, reference, work):
    names, data = columns
    p = work / "matrix.h5"
    with h5py.File(p, "w") as f:
        d = f.create_dataset("data", data=data)
        d.attrs["channel_names"] = names
    same_diagnosis(detect(detector_file, p), reference)


def test_h5py_v73_style_mat(detector_file, columns, reference, work):
    names, data = columns
    p = work / "v73.mat"
    write_v73(p, {n: data[:, i].reshape(-1, 1) for i, n in enumerate(names)})
    same_diagnosis(detect(detector_file, p), reference)
    p2 = work / "v73_matrix.mat"
    write_v73(p2, {"data": data, "names": names})
    same_diagnosis(detect(detector_file, p2), reference)


def test_pyarrow_parquet(detector_file, columns, reference, work):
    names, data = columns
    p = work / "rec.parquet"
    table = pa.table({n: data[:, i] for i, n in enumerate(names)})
    pq.write_table(table, p, row_group_size=30000)
    same_diagnosis(detect(detector_file, p), reference)
    p32 = work / "rec32.parquet"
    pq.write_table(pa.table({n: data[:, i].astype(np.float32) if n != "t" else data[:, i]
                             for i, n in enumerate(names)}), p32, compression="none")
    assert detect(detector_file, p32)["status"] in ("fault", "healthy", "inconclusive")


@pytest.fixture(scope="module")
def simulated(work):
    base = work / "sim.csv"
    args = ["simulate", "--duration", "0.1", "--seed", "5"]
    cli(*args, "--out", base)
    names = base.read_text().splitlines()[0].split(",")
    data = np.loadtxt(base, delimiter=",", skiprows=1)
    outs = {}
    for ext, extra in [("mat", []), ("h5", []), ("parquet", []), ("v73.mat", ["--format", "mat73"])]:
        p = work / f"sim.{ext}"
        cli(*args, "--out", p, *extra)
        outs[ext] = p
    return names, data, outs


def test_simulate_out_read_by_scipy(simulated):
    names, data, outs = simulated
    m = scipy.io.loadmat(outs["mat"])
    for i, n in enumerate(names):
        np.testing.assert_allclose(m[n].ravel(), data[:, i], rtol=1e-15, atol=0)


def test_simulate_out_read_by_h5py(simulated):
    names, data, outs = simulated
    with h5py.File(outs["h5"], "r") as f:
        assert list(f.attrs["channels"]) == names
        for i, n in enumerate(names):
            np.testing.assert_allclose(f[n][:], data[:, i], rtol=1e-15, atol=0)
    with h5py.File(outs["v73.mat"], "r") as f:
        for i, n in enumerate(names):
            assert f[n].attrs["MATLAB_class"] in (b"double", "double")
            np.testing.assert_allclose(np.asarray(f[n]).ravel(), data[:, i], rtol=1e-15, atol=0)


def test_simulate_out_read_by_pyarrow(simulated):
    names, data, outs = simulated
    t = pq.read_table(outs["parquet"])
    assert t.column_names == names
    for i, n in enumerate(names):
        np.testing.assert_allclose(t[n].to_numpy(), data[:, i], rtol=1e-15, atol=0)


def test_every_written_format_reads_back_in_ambfdi(simulated):
    names, _, outs = simulated
    want = cli_json("correlate", "--data", outs["mat"].with_suffix(".csv"), "--window", "0.05")
    for p in outs.values():
        got = cli_json("correlate", "--data", p, "--window", "0.05")
        assert got == want, p


def test_a_bad_file_is_an_error_naming_it(work):
    p = work / "bad.mat"
    p.write_bytes(b"not a mat file at all" * 10)
    r = cli("correlate", "--data", p, check=False)
    assert r.returncode != 0 and "bad.mat" in r.stderr
