"""`ambfdi rig from-ross` on rotors saved by ROSS itself: natural frequencies within 0.5 % of
ROSS's, and what cannot be carried over is said."""

import math

import numpy as np
import pytest

from conftest import cli, cli_json

rs = pytest.importorskip("ross")


def eb_rotor():
    steel = rs.Material(name="Steel", rho=7810, E=211e9, G_s=81.2e9)
    flags = dict(shear_effects=False, rotary_inertia=False, gyroscopic=False)
    shaft = [rs.ShaftElement(L=0.25, idl=0.0, odl=0.05, material=steel, **flags) for _ in range(6)]
    disks = [
        rs.DiskElement(n=2, m=32.59, Id=0.178, Ip=0.330),
        rs.DiskElement(n=4, m=51.53, Id=0.424, Ip=0.805),
    ]
    bearings = [
        rs.BearingElement(n=0, kxx=1e6, kyy=1.2e6, cxx=0),
        rs.BearingElement(n=6, kxx=1e6, kyy=1.2e6, cxx=0),
    ]
    return rs.Rotor(shaft, disks, bearings)


def ambfdi_frequencies(rig_file):
    m = cli_json("model", "--config", rig_file, "--speed", "0")
    return np.array([md["natural_frequency_hz"] for md in m["modes"]])


@pytest.mark.parametrize("ext", ["toml", "json"])
def test_natural_frequencies_within_half_a_percent(tmp_path, ext):
    rotor = eb_rotor()
    src = tmp_path / f"rotor.{ext}"
    rotor.save(src)
    rig = tmp_path / "rig.toml"
    r = cli("rig", "from-ross", src, "--out", rig)
    assert "no magnetic bearing" in r.stderr
    # Undamped (cxx = 0) and without an AMB: a model of it, but not a loop a detector can use.
    chk = cli("rig", "check", "--config", rig, check=False)
    assert chk.returncode == 2 and "unstable" in chk.stderr, chk.stderr
    ross_hz = np.sort(rotor.run_modal(speed=0, num_modes=24).wn) / (2 * math.pi)
    ours = np.sort(ambfdi_frequencies(rig))[:6]
    assert len(ours) == 6
    for f in ours:
        rel = np.min(np.abs(ross_hz - f)) / f
        assert rel < 0.005, (f, ross_hz)
    print("ROSS", ross_hz[:6], "ambfdi", ours)


def test_timoshenko_shear_is_said_not_carried_over(tmp_path):
    steel = rs.Material(name="Steel", rho=7810, E=211e9, G_s=81.2e9)
    shaft = [rs.ShaftElement(L=0.1, idl=0.0, odl=0.05, material=steel) for _ in range(4)]
    rotor = rs.Rotor(shaft, [], [rs.BearingElement(n=0, kxx=1e7, cxx=0), rs.BearingElement(n=4, kxx=1e7, cxx=0)])
    src = tmp_path / "t.toml"
    rotor.save(src)
    r = cli("rig", "from-ross", src)
    assert "Timoshenko" in r.stderr
    assert "shaft_rotary_inertia = true" in r.stdout


def test_a_magnetic_bearing_becomes_an_amb_axis(tmp_path):
    steel = rs.Material(name="Steel", rho=7810, E=211e9, G_s=81.2e9)
    shaft = [rs.ShaftElement(L=0.1, idl=0.0, odl=0.02, material=steel, shear_effects=False,
                             rotary_inertia=False, gyroscopic=False) for _ in range(4)]
    amb = dict(g0=1e-3, i0=1.0, ag=1e-4, nw=200, alpha=0.392, kp_pid=1.0, kd_pid=1e-3,
               k_amp=1.0, k_sense=1.0)
    brgs = [rs.MagneticBearingElement(n=0, **amb), rs.MagneticBearingElement(n=4, **amb)]
    rotor = rs.Rotor(shaft, [], brgs)
    src = tmp_path / "amb.toml"
    rotor.save(src)
    rig = tmp_path / "rig.toml"
    r = cli("rig", "from-ross", src, "--out", rig)
    assert "2 bearings, 4 AMB axes" in r.stderr
    text = rig.read_text()
    assert 'kind = "amb"' in text and 'kind = "pid"' in text
    ki = float(np.ravel(brgs[0].ki)[0])
    ours = [float(l.split("=")[1].split("#")[0]) for l in text.splitlines() if l.startswith("ki = ")]
    assert ours and all(abs(k - ki) <= 1e-9 * ki for k in ours), (ours, ki)
    assert "PID" in r.stderr
