"""pygranhet.read_lammps_dump and pygranhet.write_lammps_data: the LAMMPS golden dumps
read, data files written to the bits, and every invalid argument refused by name."""

import doctest
from pathlib import Path

import numpy as np
import pytest

import pygranhet
import pygranhet.lammps

DATA = Path(__file__).resolve().parents[2] / "crates" / "dem-core" / "tests" / "data" / "lammps"

DUMP = """ITEM: TIMESTEP
7
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS pp ff pp
0 1
-1 1
-0.5 0.5
ITEM: ATOMS vy x fx id fy radius y vx c_1
0.1 0.3 1 3 -1 0.05 0.0 2 9
0.2 0.1 2 1 -2 0.04 0.5 3 8
0.3 0.2 3 2 -3 0.03 -0.5 4 7
"""


def write(tmp_path, text, name="x.dump"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_docstring_examples_run():
    result = doctest.testmod(pygranhet.lammps, raise_on_error=False)
    assert result.attempted > 0 and result.failed == 0


def test_dump_columns_in_any_order_sorted_by_id(tmp_path):
    (f,) = pygranhet.read_lammps_dump(write(tmp_path, DUMP))
    assert f["timestep"] == 7 and f["time"] is None
    assert f["boundary"] == ["pp", "ff", "pp"]
    np.testing.assert_array_equal(f["box"], [[0, 1], [-1, 1], [-0.5, 0.5]])
    assert f["ids"].dtype == np.int64
    np.testing.assert_array_equal(f["ids"], [1, 2, 3])
    np.testing.assert_array_equal(f["radii"], [0.04, 0.03, 0.05])
    np.testing.assert_array_equal(f["positions"], [[0.1, 0.5], [0.2, -0.5], [0.3, 0.0]])
    np.testing.assert_array_equal(f["velocities"], [[3, 0.2], [4, 0.3], [2, 0.1]])
    np.testing.assert_array_equal(f["forces"], [[2, -2], [3, -3], [1, -1]])
    assert list(f["columns"]) == ["c_1"]
    np.testing.assert_array_equal(f["columns"]["c_1"], [8, 7, 9])


def test_dump_with_pathlike_and_without_optional_columns(tmp_path):
    text = DUMP.replace("vy x fx id fy radius y vx", "q x fq id fr diameter y vq")
    (f,) = pygranhet.read_lammps_dump(write(tmp_path, text))
    assert f["velocities"] is None and f["forces"] is None
    np.testing.assert_array_equal(f["radii"], [0.02, 0.015, 0.025])
    assert sorted(f["columns"]) == ["c_1", "fq", "fr", "q", "vq"]


def test_golden_dumps_hold_both_frames():
    for name in ("frictionless", "frictional"):
        frames = pygranhet.read_lammps_dump(DATA / f"{name}.dump")
        assert [f["timestep"] for f in frames] == [0, 500]
        for f in frames:
            n = len(f["ids"])
            assert n == 224 and f["positions"].shape == (n, 2)
            np.testing.assert_array_equal(f["ids"], np.arange(1, n + 1))
            assert sorted(f["columns"]) == ["mass", "omegaz"]
            # The data file's ball densities give the disks' masses.
            disk = 2650.0 * np.pi * f["radii"] ** 2
            np.testing.assert_allclose(f["columns"]["mass"], disk, rtol=1e-15)


def test_data_file_numbers_are_the_bits_given(tmp_path):
    rng = np.random.default_rng(3)
    pos = rng.uniform(0.0, 1.0, (5, 2))
    radii = rng.uniform(0.01, 0.02, 5)
    vel = rng.normal(size=(5, 2))
    spins = rng.normal(size=5)
    rho = 3 * 2650.0 / (4 * radii)
    path = tmp_path / "p.data"
    pygranhet.write_lammps_data(
        path, pos, radii, ((0, 1), (0, 1)), density=rho, velocities=vel, spins=spins, title="t"
    )
    lines = path.read_text().splitlines()
    assert lines[0] == "t" and lines[2] == "5 atoms"
    k = lines.index("Atoms # sphere")
    atoms = np.array([[float(x) for x in line.split()] for line in lines[k + 2 : k + 7]])
    np.testing.assert_array_equal(atoms[:, 0], np.arange(1, 6))
    np.testing.assert_array_equal(atoms[:, 2], 2 * radii)
    np.testing.assert_array_equal(atoms[:, 3], rho)
    np.testing.assert_array_equal(atoms[:, 4:6], pos)
    k = lines.index("Velocities")
    v = np.array([[float(x) for x in line.split()] for line in lines[k + 2 : k + 7]])
    np.testing.assert_array_equal(v[:, 1:3], vel)
    np.testing.assert_array_equal(v[:, 6], spins)
    # A uniform density, no velocities: no Velocities section.
    pygranhet.write_lammps_data(str(path), pos, 0.01, ((0, 1), (0, 1)), density=1000)
    text = path.read_text()
    assert "Velocities" not in text and " 1 0.02 1000.0 " in text


def test_golden_data_files_hold_the_dumps_first_frame():
    for name in ("frictionless", "frictional"):
        lines = (DATA / f"{name}.data").read_text().splitlines()
        k = lines.index("Atoms # sphere")
        atoms = np.array([[float(x) for x in line.split()] for line in lines[k + 2 : k + 226]])
        (f, _) = pygranhet.read_lammps_dump(DATA / f"{name}.dump")
        np.testing.assert_array_equal(atoms[:, 4:6], f["positions"])
        np.testing.assert_array_equal(atoms[:, 2], 2 * f["radii"])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("0.2 0.1 2 1", "0.2 0.1 2 3"), "line 11: atom id 3 appears twice"),
        (("ATOMS\n3", "ATOMS\n1000000000000"), "line 9: NUMBER OF ATOMS is 1000000000000"),
        (("0.05 0.0 2 9", "0.05 0.0 2"), "line 10: expected 9 values"),
        ((" radius ", " type "), "have no `radius` or `diameter`"),
        (("0.3 0.2 3 2", "0.3 0.2 3 x"), "line 12: column `id` = `x`"),
        (("BOX BOUNDS pp ff pp", "BOX BOUNDS xy xz yz pp ff pp"), "line 5: a triclinic box"),
    ],
)
def test_malformed_dumps_raise_file_error_naming_the_line(tmp_path, change, message):
    old, new = change
    assert old in DUMP
    with pytest.raises(pygranhet.FileError, match="x.dump, ") as e:
        pygranhet.read_lammps_dump(write(tmp_path, DUMP.replace(old, new)))
    assert message in str(e.value)


def test_missing_dump_is_a_file_error(tmp_path):
    with pytest.raises(pygranhet.FileError, match="nothing.dump"):
        pygranhet.read_lammps_dump(tmp_path / "nothing.dump")
    with pytest.raises(TypeError, match="`path`"):
        pygranhet.read_lammps_dump(3)  # type: ignore[arg-type]


BOX = ((0.0, 1.0), (0.0, 1.0))
POS = [[0.5, 0.5], [0.25, 0.75]]


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"positions": [[0.5, 0.5, 0.0]]}, ValueError, "`positions` must have shape"),
        ({"positions": [["a", "b"]]}, TypeError, "`positions` must be numeric"),
        ({"positions": [[0.5, np.nan], [0.1, 0.1]]}, ValueError, "`positions` must be finite"),
        ({"positions": [[0.5, 0.5], [0.25, 1.5]]}, ValueError, "atom 1 has y = 1.5, outside"),
        ({"radii": [0.1, 0.0]}, ValueError, "`radii` must be finite and > 0"),
        ({"radii": [0.1, 0.1, 0.1]}, ValueError, r"`radii` must have shape \(2,\)"),
        ({"density": -1.0}, ValueError, "`density` must be finite and > 0"),
        ({"density": [1.0]}, ValueError, "`density` must have shape"),
        ({"box": ((0, 1),)}, TypeError, "`box` must be"),
        ({"box": ((0, 1), (1, 0))}, ValueError, r"`box`: the y interval \(1.0, 0.0\)"),
        ({"box": "box"}, TypeError, "`box` must be"),
        ({"velocities": [[0, 0]]}, ValueError, "`velocities` must have shape"),
        ({"velocities": [[0, 0], [np.inf, 0]]}, ValueError, "`velocities` must be finite"),
        ({"spins": 1.0}, ValueError, r"`spins` must have shape \(2,\) to match"),
        ({"spins": [0, np.nan]}, ValueError, "`spins` must be finite"),
        ({"title": "a\nb"}, ValueError, "`title` must be one line"),
        ({"title": 3}, TypeError, "`title` must be a str"),
    ],
)
def test_invalid_data_arguments_are_refused_by_name(tmp_path, kwargs, error, match):
    args = {"positions": POS, "radii": 0.1, "box": BOX, "density": 1.0} | kwargs
    path = tmp_path / "bad.data"
    with pytest.raises(error, match=match):
        pygranhet.write_lammps_data(
            path,
            args.pop("positions"),
            args.pop("radii"),
            args.pop("box"),
            **args,
        )
    assert not path.exists()


def test_unwritable_data_file_is_a_file_error(tmp_path):
    with pytest.raises(pygranhet.FileError, match="missing"):
        pygranhet.write_lammps_data(tmp_path / "missing" / "p.data", POS, 0.1, BOX, density=1.0)
