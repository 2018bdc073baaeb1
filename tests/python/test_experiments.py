"""pygranhet.biaxial runs the experiment into its file from Python, reports progress,
and stops cleanly, after a checkpoint, when interrupted."""

from pathlib import Path

import pytest

import pygranhet

SCENE = """seed = 3
[specimen]
width = 0.12
height = 0.18
[test]
final_strain = 0.01
"""


def test_biaxial_runs_reports_progress_and_writes_a_complete_file(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE)
    calls = []
    out = tmp_path / "run.h5"
    summary = pygranhet.biaxial(out, scene=scene, progress=lambda *a: calls.append(a), every=500)
    assert summary["final_axial_strain"] >= 0.01 and summary["steps"] > 0
    # The quasi-static check and the softness of the run, from its own rows: a small
    # box's interior deviator follows the platens' within tens of percent, and the
    # paper's kn at thickness 1 m overlaps disks by a few percent of d.
    assert abs(summary["wall_interior_gap"]) < 0.3, summary["wall_interior_gap"]
    assert 0.01 < summary["overlap_mean"] < summary["overlap_max"] < 0.2, summary
    # Every `every` steps, and once more when the run is complete.
    assert calls and all(step % 500 == 0 for step, *_ in calls[:-1])
    assert calls[-1][1] == "done" and calls[-1][0] == summary["steps"]
    phases = {phase for _, phase, _, _ in calls}
    assert "shear" in phases and len(phases) >= 2
    run = pygranhet.open(out)
    assert run.status == "complete" and run.seed == 3
    with pytest.raises(pygranhet.FileError, match=r"exists; refusing .*\(pass force=True\)$"):
        pygranhet.biaxial(out, scene=scene, progress=False)


def test_an_exception_in_progress_stops_after_a_checkpoint(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE)

    def stop(step, phase, strain, q):
        if step >= 1500:
            raise KeyboardInterrupt

    out = tmp_path / "cut.h5"
    with pytest.raises(KeyboardInterrupt):
        pygranhet.biaxial(out, scene=scene, progress=stop, every=500)
    part = tmp_path / "cut.h5.part"
    assert part.exists() and not out.exists()
    run = pygranhet.open(part)
    # The interrupt wrote a checkpoint at the step it stopped at.
    assert int(run.checkpoint_steps[-1]) == 1500
    assert run.status != "complete"


def test_an_exception_after_the_run_completed_does_not_hide_it(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE)
    phases = []

    def late(step, phase, strain, q):
        phases.append(phase)
        if phase == "done":
            raise ValueError("too late")

    out = tmp_path / "late.h5"
    with pytest.warns(RuntimeWarning, match="too late.*complete"):
        summary = pygranhet.biaxial(out, scene=scene, progress=late, every=500)
    assert phases[-1] == "done"
    assert Path(summary["path"]) == out and out.exists()
    assert pygranhet.open(out).status == "complete"


def test_bad_scenes_are_scene_errors(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text("[specimen]\nwidht = 0.1\n")
    with pytest.raises(pygranhet.SceneError, match="widht"):
        pygranhet.biaxial(tmp_path / "x.h5", scene=scene, progress=False)
    with pytest.raises(ValueError, match="`every`"):
        pygranhet.biaxial(tmp_path / "y.h5", every=0)


def test_the_progress_bar_runs_to_the_scene_s_final_strain():
    from pygranhet.experiments import _final_strain

    assert _final_strain(SCENE) == 0.01
    # The preset's 15 % when the scene does not say, or cannot be read (the run then
    # reports the scene's error itself).
    assert _final_strain(None) == 0.15 and _final_strain("seed = 1\n") == 0.15
    assert _final_strain("[test\n") == 0.15 and _final_strain("test = 3\n") == 0.15


def test_accuracy_presets_apply_and_explicit_keys_win(tmp_path):
    import tomllib

    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE)
    default = pygranhet.biaxial(tmp_path / "d.h5", scene=scene, progress=False)
    fast = pygranhet.biaxial(tmp_path / "f.h5", scene=scene, accuracy="fast", progress=False)
    stored = tomllib.loads(pygranhet.open(tmp_path / "f.h5").scene)
    assert stored["accuracy"] == "fast"
    # The preset also sets the consolidation's rate (its servo cap), apart from the
    # shearing's.
    assert stored["test"]["consolidation_inertial_number"] == 1e-3
    # The fast preset doubles the time-step factor (0.4 against 0.2) and shears at
    # ten times the rate (inertial number 1e-3 against 1e-4): the same strain in clearly
    # fewer steps (the generation's length varies, so not by a fixed ratio).
    assert fast["steps"] < 0.8 * default["steps"], (fast["steps"], default["steps"])
    # A factor and inertial numbers the scene gives explicitly win over the preset's.
    pinned = tmp_path / "pinned.toml"
    pinned.write_text(
        SCENE.replace(
            "[test]\n", "[test]\ninertial_number = 1e-4\nconsolidation_inertial_number = 1e-4\n"
        )
        + "[material]\ntime_step_factor = 0.2\n"
    )
    same = pygranhet.biaxial(tmp_path / "p.h5", scene=pinned, accuracy="fast", progress=False)
    assert same["steps"] == default["steps"]
    with pytest.raises(ValueError, match="`accuracy` must be one of fast, default, accurate"):
        pygranhet.biaxial(tmp_path / "x.h5", accuracy="fastest", progress=False)
    with pytest.raises(TypeError, match="`accuracy`"):
        pygranhet.biaxial(tmp_path / "x.h5", accuracy=3, progress=False)
    assert not (tmp_path / "x.h5").exists()


def test_overrides_set_scene_keys_by_their_dotted_names(tmp_path):
    import tomllib

    import numpy as np

    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE)
    out = tmp_path / "o.h5"
    pygranhet.biaxial(
        out,
        scene=scene,
        overrides={
            "test.shear_damping_frame": "absolute",
            "test.ramp_strain": 0,
            "test.shear_damping": 0.5,
        },
        progress=False,
    )
    run = pygranhet.open(out)
    stored = tomllib.loads(run.scene)["test"]
    assert stored["shear_damping_frame"] == "absolute"
    assert stored["ramp_strain"] == 0 and stored["shear_damping"] == 0.5
    # The new columns of the shearing. The interior deviator (from full-width and
    # full-height slices) follows the platens' within the stress fluctuation of this
    # 220-disk box: a sign of q and a magnitude within a factor of two past 0.5 %.
    ts = run.timeseries
    shear = (ts["phase"] == 4) & (ts["axial_strain"] > 0.005)
    ratio = np.median(ts["q_interior"][shear] / ts["q"][shear])
    assert 0.5 < ratio < 2.0, ratio
    for name in [
        "q_interior",
        "mechanical_coordination",
        "overlap_mean",
        "overlap_max",
        "porosity",
    ]:
        assert np.isfinite(ts[name][ts["phase"] == 4]).all(), name
    with pytest.raises(pygranhet.SceneError, match="shear_dampin"):
        pygranhet.biaxial(tmp_path / "x.h5", overrides={"test.shear_dampin": 0.1}, progress=False)
    with pytest.raises(pygranhet.SceneError, match="shear_damping"):
        pygranhet.biaxial(tmp_path / "x.h5", overrides={"test.shear_damping": 1.5}, progress=False)
    with pytest.raises(TypeError, match="overrides"):
        pygranhet.biaxial(tmp_path / "x.h5", overrides={"test.shear_damping": [1]}, progress=False)
    with pytest.raises(TypeError, match="mapping"):
        pygranhet.biaxial(tmp_path / "x.h5", overrides=["test.shear_damping=1"], progress=False)
    assert not (tmp_path / "x.h5").exists()


def test_a_rust_panic_is_a_granhet_error_not_a_base_exception():
    # `_panic_for_tests` panics inside the same guard every long call goes through;
    # without it the panic would be pyo3's PanicException, a BaseException that
    # `except GranhetError` (and `except Exception`) would not catch.
    with pytest.raises(pygranhet.SimulationError, match="internal error.*boom"):
        pygranhet._native._panic_for_tests("boom")
    assert issubclass(pygranhet.SimulationError, pygranhet.GranhetError)
