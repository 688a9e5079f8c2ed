"""The Python API gives the CLI's numbers on the reference rig; round trips; errors."""

import json

import numpy as np
import pytest

import ambfdi
from conftest import SAMPLES, cli, cli_json


@pytest.fixture(scope="module")
def rig():
    return ambfdi.Rig.default()


def test_modes_match_the_cli(rig):
    m = rig.model()
    c = cli_json("model")
    assert m["stable"] is True and c["stable"] is True
    ev = np.array([complex(*e) for e in c["eigenvalues"]])
    assert m["eigenvalues"].dtype == np.complex128
    np.testing.assert_allclose(m["eigenvalues"], ev, rtol=1e-12, atol=1e-9)
    fn = np.array([md["natural_frequency_hz"] for md in c["modes"]])
    np.testing.assert_allclose(m["modes"]["natural_frequency_hz"], fn, rtol=1e-12)
    assert m["modes"]["whirl"] == [md["whirl"] for md in c["modes"]]
    at = rig.model(speed_rpm=1200.0)
    assert at["speed_rpm"] == pytest.approx(1200.0)


def test_campbell(rig):
    pts = rig.campbell([0.0, 1500.0, 3000.0])
    assert [p["speed_rpm"] for p in pts] == [0.0, 1500.0, 3000.0]
    np.testing.assert_allclose(
        pts[2]["modes"]["damped_frequency_hz"], rig.model()["modes"]["damped_frequency_hz"],
        rtol=1e-9)


def test_covariance_r_z1_z1_matches_the_cli(rig):
    labels, p = rig.covariance(noise_percent=30)
    c = cli_json("covariance", "--noise", "30")
    assert labels == c["state_labels"]
    i = labels.index("z1")
    assert p.shape == (len(labels), len(labels))
    assert p[i, i] == pytest.approx(c["P"][i][i], rel=1e-12)
    np.testing.assert_allclose(p, np.array(c["P"]), rtol=1e-10, atol=1e-30)


def test_simulate_matches_the_cli(rig, work):
    labels, t, x = rig.simulate(duration=0.05, rate=10000, seed=4, faults=["sensor-gain:z1=17000"])
    out = work / "short.csv"
    cli("simulate", "--duration", "0.05", "--seed", "4", "--fault", "sensor-gain:z1=17000",
        "--out", out)
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    header = out.read_text().splitlines()[0].split(",")
    assert header == ["t", *labels]
    assert x.shape == (500, len(labels)) and t.shape == (500,)
    np.testing.assert_allclose(t, data[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(x, data[:, 1:], rtol=1e-12, atol=1e-300)


def test_simulate_with_injection_adds_its_channels(rig):
    labels, _, x = rig.simulate(duration=0.02, inject=["z1"])
    assert "d_z1" in labels and "u_z1" in labels and "i_z1" in labels
    assert x.shape[1] == len(labels)


def test_rig_round_trips_through_toml(rig, tmp_path):
    again = ambfdi.Rig.from_toml(rig.to_toml())
    assert again.hash == rig.hash
    p = tmp_path / "rig.toml"
    p.write_text(rig.to_toml())
    assert ambfdi.Rig.from_toml(p).hash == rig.hash
    assert ambfdi.Rig.from_toml(str(p)).hash == rig.hash


def test_detector_trained_in_python_equals_the_clis(rig, detector_file, tmp_path):
    det = ambfdi.Detector.train(rig, seed=1, samples=int(SAMPLES))
    p = tmp_path / "d.json"
    det.save(p)
    assert json.loads(p.read_text()) == json.loads(detector_file.read_text())
    again = ambfdi.Detector.load(p)
    assert again.channels == det.channels and again.rate_hz == 10000.0


def without_sidecar(d):
    """A diagnosis without what the record's sidecar adds (its speed note)."""
    return {k: v for k, v in d.items() if k not in ("text", "notes")}


def test_detection_matches_the_cli(detector_file, record_csv):
    det = ambfdi.Detector.load(detector_file)
    c = cli_json("detect", "--detector", detector_file, "--data", record_csv)
    from_path = det.detect(str(record_csv))
    assert from_path == c
    assert c["status"] == "fault"
    assert c["faults"][0]["axis"] == "z4"
    # The same record as a dict of arrays (no sidecar: the speed note is missing).
    names = record_csv.read_text().splitlines()[0].split(",")
    data = np.loadtxt(record_csv, delimiter=",", skiprows=1)
    cols = {n: data[:, i] for i, n in enumerate(names)}
    assert without_sidecar(det.detect(cols)) == without_sidecar(c)
    assert det.detect(cols, speed_rpm=3000.0) == c


def test_detection_through_a_channel_map_matches_the_cli(detector_file, work):
    """A logger's record (volts, milliamperes, a keyphasor) read through its channel map."""
    rec = work / "logger.csv"
    cli("simulate", "--duration", "8", "--seed", "4", "--physical", "--out", rec)
    mp = work / "logger.map.toml"
    c = cli_json("detect", "--detector", detector_file, "--data", rec, "--map", mp)
    det = ambfdi.Detector.load(detector_file)
    assert det.detect(str(rec), map=str(mp)) == c
    assert det.detect(str(rec), map=mp.read_text()) == c
    names = rec.read_text().splitlines()[0].split(",")
    data = np.loadtxt(rec, delimiter=",", skiprows=1)
    cols = {n: data[:, i] for i, n in enumerate(names)}
    assert without_sidecar(det.detect(cols, map=str(mp))) == without_sidecar(c)
    assert c["status"] != "fault"


def test_detection_of_a_data_frame_if_pandas_is_there(detector_file, record_csv):
    pd = pytest.importorskip("pandas")
    det = ambfdi.Detector.load(detector_file)
    df = pd.read_csv(record_csv)
    got = det.detect(df)
    assert got["status"] == "fault"


def test_errors_are_exceptions_with_the_librarys_message(detector_file, tmp_path):
    with pytest.raises(ambfdi.AmbfdiError, match=r"line 2, in table \[operation\]"):
        ambfdi.Rig.from_toml("[operation]\nspeed_rpm = 'fast'\n")
    with pytest.raises(ambfdi.AmbfdiError):
        ambfdi.Rig.from_toml(tmp_path / "missing.toml")
    det = ambfdi.Detector.load(detector_file)
    with pytest.raises(ambfdi.AmbfdiError, match="lack the channel"):
        det.detect({"t": np.arange(100) / 1e4, "z1": np.zeros(100)})
    with pytest.raises(ambfdi.AmbfdiError, match="sample rate"):
        det.detect({"t": np.arange(100) / 1e3, **{c: np.zeros(100) for c in det.channels}})
    with pytest.raises(ambfdi.AmbfdiError, match="m.toml"):
        det.detect({"t": np.zeros(3)}, map=tmp_path / "m.toml")
    with pytest.raises(OSError):
        ambfdi.Detector.load(tmp_path / "none.json")
    with pytest.raises(ambfdi.AmbfdiError, match="not a record format"):
        det.detect(str(tmp_path / "x.xyz"))
    with pytest.raises(ambfdi.AmbfdiError, match="view"):
        ambfdi.Rig.default().simulate(duration=0.01, view="sideways")


def test_help_is_useful():
    doc = ambfdi.Detector.__doc__ + ambfdi.Detector.detect.__doc__
    assert "detector" in doc and "dict" in doc
    assert "Rig" in ambfdi.__doc__
