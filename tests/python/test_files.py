"""pygranhet.open reads a run file through the engine's HDF5 code; h5py, an
independent reader, must see the same numbers."""

import os
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

import pygranhet

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("GRANHET_BIN", ROOT / "target" / "release" / "granhet"))

SCENE = """seed = 7
[specimen]
width = 0.12
height = 0.18
[test]
final_strain = 0.01
[output]
snapshot_strains = [0.0, 0.01]
"""


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    if not BIN.exists():
        pytest.skip(f"granhet binary not built at {BIN} (set GRANHET_BIN)")
    d = tmp_path_factory.mktemp("files")
    scene = d / "scene.toml"
    scene.write_text(SCENE)
    out = d / "run.h5"
    subprocess.run([str(BIN), "run", str(scene), "-o", str(out)], check=True, capture_output=True)
    return out


def test_open_matches_h5py(run_file):
    run = pygranhet.open(run_file)
    assert run.seed == 7 and run.status == "complete"
    assert "width = 0.12" in run.scene
    with h5py.File(run_file, "r") as f:
        for name, values in run.timeseries.items():
            np.testing.assert_array_equal(values, f["timeseries"][name][:])
        assert len(run.snapshots) == len(f["snapshots"])
        for s in run.snapshots:
            g = f["snapshots"][s.name]
            np.testing.assert_array_equal(s.positions, g["particles/position"][:])
            np.testing.assert_array_equal(s.radii, g["particles/radius"][:])
    q = run.timeseries["q"]
    assert q.shape == run.timeseries["axial_strain"].shape and np.isfinite(q).all()
    assert run.snapshots[-1].axial_strain >= 0.01 - 1e-9
    label = run.snapshots[0].label
    assert run.snapshot(label) is run.snapshots[0]
    with pytest.raises(KeyError, match="no snapshot"):
        run.snapshot("nonexistent")


def test_a_missing_or_foreign_file_is_a_file_error(tmp_path):
    with pytest.raises(pygranhet.FileError, match="missing.h5"):
        pygranhet.open(tmp_path / "missing.h5")
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = [1, 2, 3]
    with pytest.raises(pygranhet.FileError, match="other.h5"):
        pygranhet.open(other)
