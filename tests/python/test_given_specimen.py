"""A packing of one's own as the biaxial test's specimen (`pygranhet.biaxial(specimen=)`,
`granhet run --specimen DUMP`): taken as it is, settled, consolidated and sheared, the
same bits as the engine's own generation of the same packing."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
from granhet_bin import granhet_bin

import pygranhet
from pygranhet import specimens

W, H, R = 0.06, 0.09, 0.005
KEYS = {"specimen.width": W, "specimen.height": H, "test.final_strain": 0.002}


def lattice() -> np.ndarray:
    """The engine's unperturbed hexagonal lattice of `R` in `W` x `H`, computed with the
    same floating-point operations (protocol/specimen.rs, `place_hexagonal`)."""
    s = 2.0 * R
    row = s * math.sqrt(3.0) / 2.0
    out, j = [], 0
    while (y := R + 0.0 + j * row) <= H - R - 0.0:
        shift = 0.5 * s if j % 2 else 0.0
        i = 0
        while (x := R + 0.0 + shift + i * s) <= W - R - 0.0:
            out.append((x, y))
            i += 1
        j += 1
    return np.array(out)


def same_series(a: pygranhet.RunFile, b: pygranhet.RunFile) -> None:
    assert a.timeseries.keys() == b.timeseries.keys()
    for k in a.timeseries:
        np.testing.assert_array_equal(a.timeseries[k], b.timeseries[k], err_msg=k)


def test_a_given_lattice_runs_as_the_engines_own_lattice_bit_for_bit(tmp_path) -> None:
    pos = lattice()
    rad = np.full(len(pos), R)
    own = tmp_path / "hex.h5"
    pygranhet.biaxial(own, overrides={**KEYS, "specimen.kind": "hexagonal"}, seed=4, progress=False)
    given = tmp_path / "given.h5"
    s = pygranhet.biaxial(
        given, overrides=KEYS, seed=4, progress=False, specimen=(pos, rad, ((0, 0), (W, H)))
    )
    a, b = pygranhet.open(own), pygranhet.open(given)
    same_series(a, b)
    assert s["particles"] == len(pos)
    # The file says what the specimen was, and keeps it.
    assert 'kind = "given"' in b.scene and 'kind = "hexagonal"' in a.scene
    g = b.snapshot("given")
    assert g.step == 0 and g.phase == "settle"
    np.testing.assert_array_equal(g.positions, pos)
    np.testing.assert_array_equal(g.radii, rad)
    assert [x.label for x in b.snapshots] == ["given"] + [x.label for x in a.snapshots]


def test_a_packing_or_a_snapshot_is_moved_to_the_origin_in_its_box(tmp_path) -> None:
    p = specimens.random(0.05, 0.07, seed=2)
    shifted = specimens.Packing(
        positions=p.positions + [1.0, -2.0],
        radii=p.radii,
        box=((1.0, -2.0), (1.05, -1.93)),
        step=p.step,
        phase=p.phase,
    )
    out = tmp_path / "packing.h5"
    pygranhet.biaxial(out, overrides={"test.final_strain": 0.002}, progress=False, specimen=shifted)
    run = pygranhet.open(out)
    g = run.snapshot("given")
    # Moved by the box's corner (1, -2): the rounding of one subtraction at most.
    np.testing.assert_allclose(g.positions, p.positions, rtol=0, atol=1e-15)
    assert 'kind = "given"' in run.scene and "width = 0.05" in run.scene
    assert run.box(g) == ((0.0, 0.0), pytest.approx((0.05, 0.07), abs=1e-15))
    assert run.status == "complete"

    # A snapshot has no box: the walls go on the disks' bounding box.
    snap = run.shear_snapshots()[0]
    out2 = tmp_path / "snapshot.h5"
    pygranhet.biaxial(out2, overrides={"test.final_strain": 0.002}, progress=False, specimen=snap)
    run2 = pygranhet.open(out2)
    lo = (snap.positions - snap.radii[:, None]).min(axis=0)
    hi = (snap.positions + snap.radii[:, None]).max(axis=0)
    (x0, y0), (x1, y1) = run2.box(run2.snapshot("given"))
    assert (x0, y0) == (0.0, 0.0)
    assert (x1, y1) == pytest.approx(tuple(hi - lo), rel=1e-12)


def write_dump(path, positions, radii, box) -> None:
    (x0, y0), (x1, y1) = box
    lines = [
        "ITEM: TIMESTEP",
        "7",
        "ITEM: NUMBER OF ATOMS",
        str(len(radii)),
        "ITEM: BOX BOUNDS ff ff pp",
        f"{x0!r} {x1!r}",
        f"{y0!r} {y1!r}",
        "-0.5 0.5",
        "ITEM: ATOMS id x y radius",
    ]
    # Ids in reverse order: the dump's rows are sorted by id.
    n = len(radii)
    for k in range(n - 1, -1, -1):
        x, y, r = (float(v) for v in (positions[k, 0], positions[k, 1], radii[k]))
        lines.append(f"{k + 1} {x!r} {y!r} {r!r}")
    path.write_text("\n".join(lines) + "\n")


def test_a_lammps_dump_is_the_same_specimen_from_python_and_the_cli(tmp_path) -> None:
    pos = lattice()
    rad = np.full(len(pos), R)
    dump = tmp_path / "packing.dump"
    write_dump(dump, pos, rad, ((0.0, 0.0), (W, H)))
    scene = tmp_path / "scene.toml"
    scene.write_text("seed = 4\n[test]\nfinal_strain = 0.002\n")
    py = tmp_path / "py.h5"
    pygranhet.biaxial(py, scene=scene, progress=False, specimen=dump)
    cli = tmp_path / "cli.h5"
    done = subprocess.run(
        [granhet_bin(), "run", scene, "--specimen", dump, "-o", cli],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    same_series(pygranhet.open(py), pygranhet.open(cli))
    # And the engine's own lattice of the same keys.
    own = tmp_path / "own.h5"
    pygranhet.biaxial(own, overrides={**KEYS, "specimen.kind": "hexagonal"}, seed=4, progress=False)
    same_series(pygranhet.open(own), pygranhet.open(cli))

    # A dump whose disks overlap too much is refused before any file is made.
    bad = tmp_path / "bad.dump"
    twin = pos.copy()
    twin[1] = twin[0] + [1e-4, 0.0]
    write_dump(bad, twin, rad, ((0.0, 0.0), (W, H)))
    out = tmp_path / "bad.h5"
    done = subprocess.run(
        [granhet_bin(), "run", scene, "--specimen", bad, "-o", out],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode != 0
    assert "--specimen" in done.stderr and "disks 0 and 1 overlap" in done.stderr, done.stderr
    assert not out.exists() and not (tmp_path / "bad.h5.part").exists()


def test_a_given_run_interrupted_resumes_bit_for_bit(tmp_path) -> None:
    pos = lattice()
    rad = np.full(len(pos), R)
    spec = (pos, rad, ((0.0, 0.0), (W, H)))
    keys = {**KEYS, "output.checkpoint_interval": 1000}
    whole = tmp_path / "whole.h5"
    pygranhet.biaxial(whole, overrides=keys, seed=4, progress=False, specimen=spec)

    def stop(step, phase, strain, q):
        if step >= 3000:
            raise KeyboardInterrupt

    cut = tmp_path / "cut.h5"
    with pytest.raises(KeyboardInterrupt):
        pygranhet.biaxial(cut, overrides=keys, seed=4, progress=stop, every=500, specimen=spec)
    assert (tmp_path / "cut.h5.part").exists()
    pygranhet.resume(cut, progress=False)
    same_series(pygranhet.open(whole), pygranhet.open(cut))


def test_a_bad_packing_names_what_is_wrong(tmp_path) -> None:
    pos = lattice()
    rad = np.full(len(pos), R)
    out = tmp_path / "x.h5"

    def run(**kw):
        return pygranhet.biaxial(out, overrides=KEYS, progress=False, **kw)

    twin = pos.copy()
    twin[3] = twin[2]
    with pytest.raises(pygranhet.SceneError, match=r"specimen.positions.*disks 2 and 3 overlap"):
        run(specimen=(twin, rad))
    with pytest.raises(pygranhet.SceneError, match=r"radii\[5\] = -0.005"):
        run(specimen=(pos, np.where(np.arange(len(rad)) == 5, -R, rad)))
    with pytest.raises(pygranhet.SceneError, match=r"positions\[0\].*outside the box"):
        run(specimen=(pos, rad, ((0.01, 0.0), (W, H))))
    with pytest.raises(pygranhet.SceneError, match="specimen.box"):
        run(specimen=(pos, rad), box=((0.0, 0.0), (0.0, H)))
    with pytest.raises(ValueError, match=r"radii must have shape \(55,\)"):
        run(specimen=(pos, rad[:-1]))
    with pytest.raises(ValueError, match="positions must have shape"):
        run(specimen=(pos[:, 0], rad))
    with pytest.raises(ValueError, match="`specimen` dict lacks"):
        run(specimen={"positions": pos})
    with pytest.raises(TypeError, match="`specimen` must be a Packing"):
        run(specimen=42)
    with pytest.raises(TypeError, match=r"`box` must be \(\(xmin"):
        run(specimen=(pos, rad), box=(0, 0, W, H))
    with pytest.raises(ValueError, match="`box` is the box of a given `specimen`"):
        run(box=((0, 0), (W, H)))
    # A scene cannot ask for a given specimen without giving it.
    with pytest.raises(pygranhet.SceneError, match="come from the caller"):
        pygranhet.biaxial(out, overrides={**KEYS, "specimen.kind": "given"}, progress=False)
    assert not out.exists() and not (tmp_path / "x.h5.part").exists()
