"""The heterogeneity study runner (pygranhet.study): bad study files are refused
naming the key, and the results table is the same bit for bit serially, on a
2-worker LocalCluster, on a real scheduler with two `dask worker` processes, with a
worker killed mid-study and after the client was killed and the study rerun."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import pygranhet
from pygranhet import study
from pygranhet.analysis import PackingStructure

pytest.importorskip("dask.distributed")
pytest.importorskip("pyarrow")

# Five specimens of 144-299 disks over three families, sheared to 2 % (a few
# seconds each on one core): enough for the runner's paths, not for physics.
TINY = {
    "name": "tiny",
    "seeds": [1, 2],
    "scene": {
        "specimen": {"width": 0.14, "height": 0.2},
        "test": {"final_strain": 0.02},
        "output": {"snapshot_strains": [0.0, 0.01, 0.02]},
    },
    "family": [
        {"name": "random"},
        {
            "name": "hexagonal",
            "set": {"specimen.kind": "hexagonal"},
            "key": "specimen.perturbation",
            "levels": [0.02, 0.3],
            "seeds": [1],
        },
        {"name": "friction", "key": "specimen.friction", "levels": [0.4], "seeds": [3]},
    ],
}


def table_bytes(directory: Path) -> bytes:
    import pyarrow.parquet as pq

    t = pq.read_table(directory / study.RESULTS)
    assert t.num_rows == 5
    return (directory / study.RESULTS_CSV).read_bytes() + repr(t.to_pylist()).encode()


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("serial")
    s = study.run(TINY, out, serial=True)
    assert s["specimens"] == 5 and s["families"] == ["random", "hexagonal", "friction"]
    return out


def test_a_serial_study_writes_its_table_summary_and_figure(serial: Path, tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    rows = pq.read_table(serial / study.RESULTS).to_pylist()
    assert [r["id"] for r in rows] == [
        "random-00-s1",
        "random-00-s2",
        "hexagonal-00-s1",
        "hexagonal-01-s1",
        "friction-00-s3",
    ]
    # The nearly perfect lattice against the random packings (issue 13's measured map:
    # perturbation 0.02 r gives mean h_r about 0.004, random packings about 0.2).
    by = {r["id"]: r for r in rows}
    assert by["hexagonal-00-s1"]["mean_h_r"] < 0.05 < 0.1 < by["random-00-s1"]["mean_h_r"]
    assert by["hexagonal-00-s1"]["psi6"] > 0.95 > by["random-00-s1"]["psi6"]
    for r in rows:
        assert r["particles"] > 100  # the perturbed lattice is sparser (144 disks)
        assert 0.0 < r["porosity"] < 0.3
        assert 3.0 < r["mechanical_coordination"] < 6.5
        assert r["file"] == f"runs/{r['id']}.h5"
        assert (serial / r["file"]).is_file()
        assert r["software_version"] == pygranhet.__version__
        assert math.isfinite(r["global_peak_q"]) and r["global_peak_q"] > 0
        assert 0 < r["friction_angle_deg"] < 60
    # The peaks' uncertainty from the seeds of a level: the random family's two.
    g = [by["random-00-s1"]["global_peak_q"], by["random-00-s2"]["global_peak_q"]]
    assert by["random-00-s1"]["level_seeds"] == 2
    assert by["random-00-s2"]["level_global_peak_q_std"] == float(np.std(g, ddof=1))
    assert math.isnan(by["friction-00-s3"]["level_global_peak_q_std"])  # one seed
    s = (serial / study.SUMMARY).read_text()
    assert '"fits"' in s and '"first_peak_q~mean_h_r"' in s
    assert (serial / study.FIGURE).stat().st_size > 10_000
    # Its axes are typeset: peaks against mean h_r and h_t.
    summary = json.loads(s)
    fig = study._draw(tmp_path, rows, summary)
    labels = [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes]
    assert labels == [
        (study.XLABELS[h], study.YLABELS[p])
        for p in ("first_peak_q", "global_peak_q")
        for h in ("mean_h_r", "mean_h_t")
    ]
    assert all(x.startswith("mean $h_") and y.endswith("(kPa)") for x, y in labels)


def test_the_covariates_are_the_engines_own_figures(serial: Path) -> None:
    run = pygranhet.open(serial / "runs" / "random-00-s1.h5")
    ref = run.shear_snapshots()[0]
    p = PackingStructure().compute(ref.positions, ref.radii, run.contacts(ref), run.box(ref))
    rows = run.shear_rows()
    # Counted the same way: exactly. Overlaps recomputed from the positions (pairs) and
    # the walls (wall contacts) against the engine's own overlaps: a few ulps apart.
    assert p.mechanical_coordination == rows["mechanical_coordination"][0]
    assert p.porosity == pytest.approx(rows["porosity"][0], rel=1e-12)
    assert p.mean_overlap == pytest.approx(rows["overlap_mean"][0], rel=1e-12)
    assert p.max_overlap == pytest.approx(rows["overlap_max"][0], rel=1e-12)


def test_the_threshold_sweep_reads_the_engines_curve_as_the_engine_does(serial: Path) -> None:
    from pygranhet.analysis import CoupleStressSize

    run = pygranhet.open(serial / "runs" / "random-00-s1.h5")
    ref = run.shear_snapshots()[0]
    args = (ref.positions, ref.radii, run.contacts(ref), run.box(ref))
    for t in (0.02, 0.05, 0.1, 0.3):
        cs = CoupleStressSize(threshold=t).compute(*args)
        size = cs.characterization_size_over_d
        got = study._size_at(cs, t)
        assert (size is None and math.isnan(got)) or got == size, (t, size, got)
    import pyarrow.parquet as pq

    rows = {r["id"]: r for r in pq.read_table(serial / study.RESULTS).to_pylist()}
    r = rows["random-00-s1"]
    cs = CoupleStressSize().compute(*args)
    for t in study.THRESHOLD_SWEEP:
        want = study._size_at(cs, t)
        got = r[f"characterization_size_over_d_t{round(100 * t):02d}"]
        assert (math.isnan(want) and math.isnan(got)) or want == got


def test_two_local_workers_give_the_serial_table_bit_for_bit(serial: Path, tmp_path: Path) -> None:
    study.run(TINY, tmp_path, workers=2)
    assert table_bytes(tmp_path) == table_bytes(serial)


def test_a_rerun_reuses_every_complete_run(serial: Path, tmp_path: Path) -> None:
    out = tmp_path / "again"
    shutil.copytree(serial, out)
    s = study.run(TINY, out, serial=True)
    assert {v["how"] for v in s["runs"].values()} == {"reused"}
    assert table_bytes(out) == table_bytes(serial)


def test_a_worker_killed_mid_study_leaves_the_table_unchanged(serial: Path, tmp_path: Path) -> None:
    from dask.distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        killed: list[int] = []

        def kill_one() -> None:
            # Once a run is under way (its .part exists), kill the worker process
            # that writes it; the nanny starts a new one and dask retries the task.
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not killed:
                parts = list((tmp_path / "runs").glob("*.h5.part"))
                if parts:
                    pids = client.run(os.getpid)
                    pid = next(iter(pids.values()))
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                time.sleep(0.05)

        t = threading.Thread(target=kill_one)
        t.start()
        study.run(TINY, tmp_path, scheduler=cluster.scheduler_address)
        t.join()
    assert killed, "no worker was killed: the test did not test anything"
    assert table_bytes(tmp_path) == table_bytes(serial)


def test_a_killed_client_resumes_on_rerun(serial: Path, tmp_path: Path) -> None:
    import json

    (tmp_path / "tiny.json").write_text(json.dumps(TINY))
    code = (
        "import json, sys; from pygranhet import study; "
        f"study.run(json.load(open({str(tmp_path / 'tiny.json')!r})), sys.argv[1], serial=True)"
    )
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-c", code, str(out)])
    # Kill it in the middle of its second specimen's run.
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "runs" / "random-00-s2.h5.part").exists():
            # Past placement, before the end (the run takes about a second).
            time.sleep(0.2)
            break
        time.sleep(0.02)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert (out / "runs" / "random-00-s1.h5").exists()
    # Killed mid-run: the second run is left as its .part, not complete.
    assert (out / "runs" / "random-00-s2.h5.part").exists()
    assert not (out / "runs" / "random-00-s2.h5").exists()
    assert not (out / study.RESULTS).exists()
    s = study.run(TINY, out, serial=True)
    how = {k: v["how"] for k, v in s["runs"].items()}
    assert how["random-00-s1"] == "reused"
    assert how["random-00-s2"] == "resumed"
    assert table_bytes(out) == table_bytes(serial)


def test_a_real_scheduler_and_two_dask_workers_give_the_same_table(
    serial: Path, tmp_path: Path
) -> None:
    bindir = Path(sys.executable).parent
    dask = shutil.which("dask", path=str(bindir)) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed")
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    sched = subprocess.Popen(
        [
            dask,
            "scheduler",
            "--port",
            "0",
            "--dashboard-address",
            ":0",
            "--scheduler-file",
            str(tmp_path / "sched.json"),
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    procs = [sched]
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "sched.json").exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        import json

        address = json.loads((tmp_path / "sched.json").read_text())["address"]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [dask, "worker", address, "--nthreads", "1", "--nworkers", "1"],
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        study.run(TINY, tmp_path / "out", scheduler=address)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    assert table_bytes(tmp_path / "out") == table_bytes(serial)


@pytest.mark.parametrize(
    ("change", "names"),
    [
        ({"sedes": [1]}, "sedes"),
        ({"seeds": []}, "seeds"),
        ({"seeds": [1, 1]}, "seeds"),
        ({"family": []}, "family"),
        ({"analysis": {"min_prominence": -1}}, "analysis.min_prominence"),
        ({"analysis": {"couple": True}}, "analysis.couple"),
        ({"family": [{"name": "a", "levels": [0.1]}]}, "key"),
        ({"family": [{"name": "a", "lvels": [0.1]}]}, "family[0].lvels"),
        ({"family": [{"name": "a"}, {"name": "a"}]}, "named twice"),
        (
            {"family": [{"name": "h", "key": "specimen.perturbation", "levels": [0.1, 0.9]}]},
            "specimen.perturbation",
        ),
        ({"family": [{"name": "h", "key": "specimen.nonsense", "levels": [1]}]}, "nonsense"),
        ({"scene": {"seed": 3}}, "scene.seed"),
    ],
)
def test_a_bad_study_file_is_refused_naming_the_key(
    change: dict, names: str, tmp_path: Path
) -> None:
    bad = {**TINY, **change}
    with pytest.raises(study.StudyError, match=names.replace(".", r"\.").replace("[", r"\[")):
        study.run(bad, tmp_path / "out", serial=True)
    # Refused before anything ran: no run file was written.
    assert not (tmp_path / "out" / "runs").exists()


def test_a_bad_level_names_its_family_and_level(tmp_path: Path) -> None:
    bad = {
        **TINY,
        "family": [{"name": "h", "key": "specimen.perturbation", "levels": [0.1, 0.9]}],
    }
    with pytest.raises(study.StudyError, match=r"family 'h'\.levels\[1\], seed 1"):
        study.load(bad)


def test_another_study_in_the_same_directory_is_refused(serial: Path, tmp_path: Path) -> None:
    out = tmp_path / "copy"
    shutil.copytree(serial, out)
    other = {**TINY, "name": "other"}
    with pytest.raises(FileExistsError, match="another study"):
        study.run(other, out, serial=True)


def test_the_fit_statistics_on_a_known_line() -> None:
    rng = np.random.default_rng(5)
    x = np.linspace(0.0, 0.5, 30)
    y = 100e3 + 200e3 * x + rng.normal(0, 2e3, x.size)
    z = np.column_stack([rng.normal(size=x.size), rng.normal(size=x.size)])
    f = study.fit(x, y, z)
    assert f["slope"] == pytest.approx(200e3, rel=0.05)
    assert f["slope_ci95"][0] < 200e3 < f["slope_ci95"][1]
    assert f["verdict"] == "resolved" and f["p_value"] < 1e-10
    assert f["partial_r"] > 0.99
    # No relation: the slope's interval holds zero.
    g = study.fit(x, 100e3 + rng.normal(0, 2e3, x.size), z)
    assert g["slope_ci95"][0] < 0 < g["slope_ci95"][1]
    assert g["p_value"] > 0.01
    # The t distribution's p-value against known values (t = 2.086, 20 dof: 0.05).
    assert study.t_pvalue(2.086, 20) == pytest.approx(0.05, abs=2e-4)
    assert study.t_pvalue(0.0, 7) == pytest.approx(1.0)
