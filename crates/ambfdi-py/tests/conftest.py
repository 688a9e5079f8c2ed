"""Shared fixtures: the CLI binary (AMBFDI_BIN, set by .ci/run), a small detector trained by the
CLI, and a faulty record simulated by the CLI."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
BIN = os.environ.get("AMBFDI_BIN", str(ROOT / "target" / "release" / "ambfdi"))
SAMPLES = "60"


def cli(*args, check=True):
    """Run the ambfdi binary; return stdout."""
    p = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"ambfdi {' '.join(map(str, args))} failed:\n{p.stderr}")
    return p


def cli_json(*args):
    return json.loads(cli(*args, "--json").stdout)


@pytest.fixture(scope="session")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("ambfdi")


@pytest.fixture(scope="session")
def detector_file(work):
    path = work / "detector.json"
    cli("train", "--seed", "1", "--samples", SAMPLES, "--out", path)
    return path


@pytest.fixture(scope="session")
def record_csv(work):
    """8 s of the reference rig with the sensor of z4 at 16000 V/m, as CSV."""
    path = work / "faulty.csv"
    cli("simulate", "--duration", "8", "--seed", "3", "--fault", "sensor-gain:z4=16000",
        "--out", path)
    return path
