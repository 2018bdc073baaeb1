"""pygranhet.open reads a run file through the engine's HDF5 code; h5py, an
independent reader, must see the same numbers."""

import subprocess

import h5py
import numpy as np
import pytest
from granhet_bin import granhet_bin

import pygranhet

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
    BIN = granhet_bin()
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


def test_a_missing_or_foreign_file_is_a_file_error(tmp_path, capfd):
    with pytest.raises(pygranhet.FileError, match="missing.h5"):
        pygranhet.open(tmp_path / "missing.h5")
    # One message, not the HDF5 library's error stack on stderr.
    assert "HDF5-DIAG" not in capfd.readouterr().err
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = [1, 2, 3]
    with pytest.raises(pygranhet.FileError, match="other.h5"):
        pygranhet.open(other)


def test_snapshot_contacts_walls_and_shear_rows_match_h5py(run_file):
    run = pygranhet.open(run_file)
    shear = run.shear_snapshots()
    assert [s.phase for s in shear] == ["shear", "done"] and shear[0].axial_strain == 0.0
    rows = run.shear_rows()
    codes = {pygranhet._native.PHASES.index(p) for p in ("shear", "done")}
    assert set(np.unique(rows["phase"])) == codes and rows["q"].size > 2
    assert rows["q"].size < run.timeseries["q"].size
    with h5py.File(run_file, "r") as f:
        for s in shear:
            g = f["snapshots"][s.name]
            c = run.contacts(s)
            kind = g["contacts/kind"][:]
            i, j = g["contacts/i"][:], g["contacts/j"][:]
            particle, wall = kind == 0, kind == 1
            assert particle.any() and wall.any() and (particle | wall).all()
            np.testing.assert_array_equal(c["pairs"], np.stack([i, j], axis=1)[particle])
            np.testing.assert_array_equal(c["points"], g["contacts/point"][:][particle])
            np.testing.assert_array_equal(c["forces"], g["contacts/force"][:][particle])
            np.testing.assert_array_equal(
                c["normal_force"], g["contacts/normal_force"][:][particle]
            )
            np.testing.assert_array_equal(c["images"], g["contacts/image"][:][particle])
            assert c["images"].shape == (len(c["pairs"]), 2) and not c["images"].any()
            np.testing.assert_array_equal(c["wall_particles"], i[wall])
            np.testing.assert_array_equal(c["wall_index"], j[wall])
            np.testing.assert_array_equal(c["wall_forces"], g["contacts/force"][:][wall])
            a = run.arrays(s.label)
            np.testing.assert_array_equal(a["velocities"], g["particles/velocity"][:])
            np.testing.assert_array_equal(a["walls"]["stress"], g["walls/stress"][:])
            point, normal = g["walls/point"][:], g["walls/normal"][:]
            (x0, y0), (x1, y1) = run.box(s)
            # Each side of the box is the wall whose normal points that way into it.
            for value, n in ((x0, (1, 0)), (y0, (0, 1)), (x1, (-1, 0)), (y1, (0, -1))):
                k = int(np.flatnonzero(np.all(np.isclose(normal, n), axis=1))[0])
                assert value == point[k][0 if n[0] else 1]
            assert np.all(s.positions[:, 0] - s.radii > x0 - 1e-3)
            assert np.all(s.positions[:, 1] + s.radii < y1 + 1e-3)
    with pytest.raises(KeyError, match="no snapshot labelled"):
        run.contacts("nonexistent")
    with pytest.raises(TypeError, match="`snapshot`"):
        run.box(3)


def test_a_format_version_1_file_reads_its_missing_columns_as_nan():
    # Written by granhet 0.1.0 at format version 1 (see crates/dem-core/tests/shearing.rs).
    from pathlib import Path

    part = Path(__file__).resolve().parents[2] / "crates/dem-core/tests/data/format_v1_tiny.h5.part"
    run = pygranhet.open(part)
    ts = run.timeseries
    with h5py.File(part, "r") as f:
        assert f.attrs["format_version"] == 1
        assert "q_interior" not in f["timeseries"]
        np.testing.assert_array_equal(ts["q"], f["timeseries"]["q"][:])
    for name in [
        "q_interior",
        "mechanical_coordination",
        "overlap_mean",
        "overlap_max",
        "porosity",
    ]:
        assert ts[name].shape == ts["q"].shape and np.isnan(ts[name]).all(), name


def test_snapshots_by_strain_and_name_short_reprs_and_named_phases(tmp_path):
    out = tmp_path / "r.h5"
    scene = tmp_path / "s.toml"
    scene.write_text(
        "[specimen]\nwidth = 0.05\nheight = 0.075\n[test]\nfinal_strain = 0.01\n"
        "[output]\nsnapshot_strains = [0.0, 0.005, 0.01]\n"
    )
    pygranhet.biaxial(out, scene=scene, progress=False)
    run = pygranhet.open(out)
    shear = run.shear_snapshots()
    assert run.snapshot(strain=0.0051) is min(shear, key=lambda s: abs(s.axial_strain - 0.0051))
    # Exact: the snapshot asked for at 0.005, recorded at the first step past it.
    assert run.snapshot(strain=0.005, exact=True) is shear[1]
    assert shear[1].axial_strain >= 0.005
    with pytest.raises(KeyError, match="no snapshot at axial strain 0.0051"):
        run.snapshot(strain=0.0051, exact=True)
    assert run.snapshot(name=shear[2].name) is shear[2]
    with pytest.raises(TypeError, match="exactly one of"):
        run.snapshot(label=shear[0].label, strain=0.0)
    # Short reprs: a few hundred characters, not the arrays.
    assert len(repr(run)) < 300 and "status='complete'" in repr(run)
    assert len(repr(shear[0])) < 300 and "particles=" in repr(shear[0])
    phases = run.phases
    assert len(phases) == len(run.timeseries["phase"])
    assert phases[0] in pygranhet._native.PHASES and phases[-1] == "done"
    assert "shear" in phases
