"""python -m pygranhet paper: the quick run (once per session) makes every figure as
a real PNG of the size its figure and dpi give, and a summary whose numbers agree
with each other, with the run files and with an independent recomputation;
invalid arguments and existing outputs are refused before anything runs."""

import json
import math
import os
import struct
import subprocess
import sys
import time
import tomllib
import zlib
from pathlib import Path

import numpy as np
import pytest

import pygranhet
from pygranhet import paper
from pygranhet.analysis import FirstPeak

ROOT = Path(__file__).resolve().parents[2]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "pygranhet", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    pytest.importorskip("matplotlib")
    out = tmp_path_factory.mktemp("paper") / "figures"
    t0 = time.perf_counter()
    done = cli("paper", "--out", str(out), "--quick", "--quiet")
    elapsed = time.perf_counter() - t0
    assert done.returncode == 0, done.stderr
    print(f"quick paper run: {elapsed:.1f} s")
    return out, json.loads((out / "summary.json").read_text())


def png_size(path):
    """(width, height) from the IHDR chunk, after checking the signature, the chunk
    layout and its CRC, and that the file ends with an IEND chunk."""
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f"{path.name}: not a PNG signature"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13, f"{path.name}: first chunk is not IHDR"
    body = data[16 : 16 + length]
    (crc,) = struct.unpack(">I", data[16 + length : 20 + length])
    assert crc == zlib.crc32(kind + body), f"{path.name}: IHDR CRC mismatch"
    assert data[-12:] == b"\x00\x00\x00\x00IEND\xaeB`\x82", f"{path.name}: no IEND chunk"
    return struct.unpack(">II", body[:8])


def test_every_figure_is_a_png_of_the_expected_size(quick):
    out, summary = quick
    # The figure set of the issue, by name.
    assert set(paper.FIGURES) == {
        "heterogeneity_A.png",
        "heterogeneity_histograms.png",
        "strain_maps_A.png",
        "force_chains_A.png",
        "stress_strain.png",
        "band_tracking.png",
        "peak_regression.png",
        "couple_stress_size.png",
    }
    assert paper.DPI == 100
    for name, (w, h) in paper.FIGURES.items():
        size = png_size(out / name)
        assert size == (round(w * paper.DPI), round(h * paper.DPI)), name
        assert summary["figures"][name] == {"width_px": size[0], "height_px": size[1]}
        # A drawn figure, not an empty canvas: compressed, it still holds tens of KB.
        assert (out / name).stat().st_size > 20_000, name
    assert png_size(out / "stress_strain.png") == (1200, 450)


def test_summary_numbers_are_consistent(quick):
    out, summary = quick
    assert summary["mode"] == "quick" and summary["software_version"] == pygranhet.__version__
    specimens = summary["specimens"]
    assert list(specimens) == ["A", "B", "C", "D"]
    for name, s in specimens.items():
        assert s["seed"] == paper.SEEDS[name]
        # Reduced specimens: about 1000 disks of the paper's 5 mm radius.
        assert 500 < s["particles"] < 3000
        assert s["mean_diameter"] == pytest.approx(0.01, rel=1e-3)
        het = s["heterogeneity"]
        for key in ("mean_h_r", "mean_h_t", "std_h_r", "std_h_t"):
            assert math.isfinite(het[key]) and het[key] > 0, (name, key)
        assert 0 < het["n_included"] < s["particles"]
        first, peak = s["first_peak"], s["global_peak"]
        # A quasi-static curve may have no first peak distinct from its global
        # maximum; the summary then says so instead of inventing one.
        if first is None:
            assert s["first_peak_note"].startswith("no first peak"), s["first_peak_note"]
        else:
            assert 0 < first["strain"] <= peak["strain"] and 0 < first["q"] <= peak["q"]
        assert s["final_axial_strain"] >= paper.QUICK["test"]["final_strain"] - 1e-6
        # The servo holds the lateral walls at the confining stress: within the 2 % of
        # the biaxial issue over the whole shearing (the quick specimens measure
        # 0.4-1.1 % with the servo's integral term; walls that did not follow would
        # see the lateral stress grow with q, by tens of percent).
        assert s["confining_stress"] == 300e3
        assert 0 <= s["lateral_stress_max_deviation"] < 0.02
        band = s["band"]
        if band["mode"] == "diffuse_bulging":
            # No band in the last snapshot: no inclination is invented for it.
            assert band["inclination_deg"] is None and band["thickness"] is None
        else:
            assert 0 <= band["inclination_deg"] < 180
            (x0, y0), (x1, y1) = s["reference_box"]
            assert 0 < band["thickness"] < math.hypot(x1 - x0, y1 - y0)
        assert band["track"]["axial_strain"][-1] == band["axial_strain"]
        assert (
            len(band["track"]["inclination_deg"])
            == len(paper.QUICK["output"]["snapshot_strains"]) - 1
        )
        cs = s["couple_stress"]
        assert cs["characterization_size_over_d"] >= 1.0
        assert cs["characterization_size"] == pytest.approx(
            cs["characterization_size_over_d"] * s["mean_diameter"], rel=1e-9
        )
    # The regression line is the least-squares line through the summary's own points.
    have = [k for k in "ABCD" if specimens[k]["first_peak"] is not None]
    distinct = [
        k
        for k in have
        if specimens[k]["first_peak"]["strain"] != specimens[k]["global_peak"]["strain"]
    ]
    # The summary says whether the fits are of first peaks or of global maxima.
    note = summary["regression"]["peaks"]
    assert note.startswith("first peaks before") if distinct else note.startswith("no specimen")
    # The global maxima against heterogeneity, always over the four specimens.
    for field in ("h_r", "h_t"):
        reg = summary["regression_global"][field]
        x = [specimens[k]["heterogeneity"][f"mean_{field}"] for k in "ABCD"]
        y = [specimens[k]["global_peak"]["q"] for k in "ABCD"]
        assert reg["n"] == 4
        assert reg["slope"] == pytest.approx(np.polyfit(x, y, 1)[0], rel=1e-9)
    for field in ("h_r", "h_t"):
        reg = summary["regression"][field]
        assert reg["n"] == len(have) and reg["specimens"] == have
        if len(have) < 3:
            # Fewer than three first peaks: no line is fitted.
            assert reg["slope"] is None and reg["r"] is None
            continue
        x = [specimens[k]["heterogeneity"][f"mean_{field}"] for k in have]
        y = [specimens[k]["first_peak"]["q"] for k in have]
        slope, intercept = np.polyfit(x, y, 1)
        assert reg["slope"] == pytest.approx(slope, rel=1e-9)
        assert reg["intercept"] == pytest.approx(intercept, rel=1e-9)
        assert reg["r"] == pytest.approx(np.corrcoef(x, y)[0, 1], abs=1e-12)


def test_summary_agrees_with_the_run_files(quick):
    out, summary = quick
    for name, s in summary["specimens"].items():
        assert s["run"] == f"runs/specimen_{name.lower()}.h5"
        run = pygranhet.open(out / s["run"])
        assert run.status == "complete" and run.seed == s["seed"]
        rows = run.shear_rows()
        peak = FirstPeak(**paper.FIRST_PEAK).compute(
            rows["axial_strain"],
            rows["q"],
            volumetric=rows["volumetric_strain"],
            sliding=rows["sliding_fraction"],
        )
        # The detector reads the curve on a 0.02 % strain grid: its global maximum is
        # the grid's, at most the largest recorded q and within the rise of q over one
        # grid step of it (0.02 % of strain at the start's stiffness, 1.5e8 Pa here).
        assert s["global_peak"]["q"] == peak.global_stress
        assert rows["q"].max() - 1.5e8 * 2e-4 <= peak.global_stress <= rows["q"].max()
        if peak.first is None:
            assert s["first_peak"] is None
        else:
            assert s["first_peak"] == {"strain": peak.first_strain, "q": peak.first_stress}
        # The markers round-trip through JSON exactly (floats are written by repr).
        for key in ("dilatancy_onset", "max_dilatancy_rate", "sliding_jump"):
            assert s["peak_markers"][key] == getattr(peak, key), key
        lateral = np.abs(rows["sigma_lateral"] - 300e3).max() / 300e3
        assert s["lateral_stress_max_deviation"] == lateral
        scene = tomllib.loads(run.scene)
        assert scene["specimen"]["width"] == paper.QUICK["specimen"]["width"]


def test_the_same_seed_gives_the_same_numbers(quick, tmp_path):
    """Specimen A's scene run again and analysed gives its summary bit for bit."""
    out, summary = quick
    again = tmp_path / "a.h5"
    scene = out / "runs" / "specimen_a.toml"
    pygranhet.biaxial(again, scene=scene, progress=False)
    redo = paper._finite(paper._Specimen("A", pygranhet.open(again)).summary())
    expected = dict(summary["specimens"]["A"])
    assert expected.pop("run") == "runs/specimen_a.h5"
    assert redo == expected


def test_existing_outputs_are_refused_without_force(quick):
    out, _ = quick
    before = {p: p.stat().st_mtime_ns for p in out.iterdir() if p.is_file()}
    with pytest.raises(FileExistsError, match="--force"):
        paper.run(out, quick=True)
    done = cli("paper", "--out", str(out), "--quick", "--quiet")
    assert done.returncode == 2 and "outputs exist" in done.stderr
    # examples/paper.py reads the example scenes, then refuses the same way.
    example = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "paper.py"), "--out", str(out), "--quick"],
        capture_output=True,
        text=True,
    )
    assert example.returncode == 2 and "outputs exist" in example.stderr
    assert {p: p.stat().st_mtime_ns for p in out.iterdir() if p.is_file()} == before


def test_invalid_arguments_are_clear_errors(tmp_path):
    scene = ROOT / "examples" / "specimen_a.toml"
    with pytest.raises(ValueError, match="`scenes` must be 4"):
        paper.run(tmp_path / "a", scenes=[scene])
    with pytest.raises(ValueError, match="`scenes` must be 4"):
        paper.run(tmp_path / "a", scenes=str(scene))
    with pytest.raises(ValueError, match="is not a file"):
        paper.run(tmp_path / "a", scenes=[tmp_path / "missing.toml"] * 4)
    bad = tmp_path / "bad.toml"
    bad.write_text("seed = = 1\n")
    with pytest.raises(ValueError, match="not valid TOML"):
        paper.run(tmp_path / "a", scenes=[bad] * 4)
    a_file = tmp_path / "file"
    a_file.write_text("")
    with pytest.raises(ValueError, match="not a directory"):
        paper.run(a_file)
    with pytest.raises(TypeError, match="`out`"):
        paper.run(3)
    with pytest.raises(TypeError, match="`quick`"):
        paper.run(tmp_path / "a", quick="yes")
    with pytest.raises(TypeError, match="`progress`"):
        paper.run(tmp_path / "a", progress=3)
    # Nothing was run or written.
    assert not (tmp_path / "a").exists()
    with pytest.raises(SystemExit) as e:
        paper.main(["--quick"])
    assert e.value.code == 2
    for args, message in (
        ([], "command"),
        (["figures"], "invalid choice"),
        (["paper"], "--out"),
        (["paper", "--out", str(tmp_path / "b"), "--scenes", str(scene)], "--scenes"),
        (["paper", "--out", str(tmp_path / "b"), "--frobnicate"], "unrecognized"),
    ):
        done = cli(*args)
        assert done.returncode == 2 and message in done.stderr, (args, done.stderr)
    assert not (tmp_path / "b").exists()


def test_quick_scenes_keep_everything_but_the_reduced_keys():
    for k in "abcd":
        text = (ROOT / "examples" / f"specimen_{k}.toml").read_text()
        scene = tomllib.loads(text)
        assert tomllib.loads(paper.scene_text(scene, quick=False)) == scene
        quick = tomllib.loads(paper.scene_text(scene, quick=True))
        for table, values in paper.QUICK.items():
            assert quick[table] == scene.get(table, {}) | values
        assert quick["seed"] == paper.SEEDS[k.upper()]
        assert quick["material"] == scene["material"]
    # The default scenes are the preset with the examples' seeds.
    assert tomllib.loads(paper.scene_text({"seed": 3}, quick=False)) == {"seed": 3}
    with pytest.raises(ValueError, match="not finite"):
        paper.scene_text({"test": {"final_strain": float("nan")}}, quick=False)
    assert os.path.basename(paper.outputs("x")[0]) in paper.FIGURES


def test_reuse_analyses_the_complete_runs_again_without_running(quick):
    out, summary = quick
    runs = sorted((out / "runs").glob("*.h5"))
    stamps = [p.stat().st_mtime_ns for p in runs]
    # Without --reuse (or --force) the existing outputs are refused ...
    refused = cli("paper", "--out", str(out), "--quick", "--quiet")
    assert refused.returncode == 2 and "exist" in refused.stderr
    # ... with it the same runs give the same summary, and no run file is written.
    done = cli("paper", "--out", str(out), "--quick", "--quiet", "--reuse")
    assert done.returncode == 0, done.stderr
    assert [p.stat().st_mtime_ns for p in runs] == stamps
    assert json.loads((out / "summary.json").read_text()) == summary
