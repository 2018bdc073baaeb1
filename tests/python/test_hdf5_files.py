"""The run files of `granhet`, read with h5py as an independent reader.

A small biaxial run is killed with SIGKILL after its third checkpoint: h5py opens
the partial file and the newest checkpoints, kept in files of their own beside it.
The resumed, complete file is then checked for its layout, its XDMF sidecar, and a
physical identity that does not go through the writer's own bookkeeping: the wall
stresses stored in each snapshot equal the sum of the stored wall-contact forces
over the wall's length.
"""

import signal
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest
from granhet_bin import granhet_bin

SCENE = """seed = 5
[specimen]
width = 0.15
height = 0.225
[test]
final_strain = 0.02
[output]
checkpoint_interval = 1000
snapshot_strains = [0.0, 0.01, 0.02]
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    BIN = granhet_bin()
    d = tmp_path_factory.mktemp("granhet")
    scene = d / "scene.toml"
    scene.write_text(SCENE)
    out = d / "run.h5"
    p = subprocess.Popen(
        [str(BIN), "run", str(scene), "-o", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    for line in p.stderr:
        if line.startswith("checkpoint 3 "):
            break
    else:
        pytest.fail("run ended before its third checkpoint")
    p.send_signal(signal.SIGKILL)
    p.wait()
    part = Path(str(out) + ".part")
    assert part.exists() and not out.exists()
    cdir = Path(str(out) + ".checkpoints")
    files = sorted(cdir.glob("checkpoint-*.h5"), key=lambda p: int(p.stem.split("-")[1]))
    checkpoints = []
    for cp in files:
        with h5py.File(cp, "r") as f:
            checkpoints.append(
                {
                    "format": f.attrs["format"],
                    "complete": int(f.attrs["complete"]),
                    "step": int(f.attrs["step"]),
                    "rows": int(f.attrs["timeseries_rows"]),
                    "stored_rows": len(f["timeseries/step"]),
                    "state": sorted(f["state"].keys()),
                }
            )
    with h5py.File(part, "r") as f:
        killed = {
            "status": f.attrs["status"],
            "in_file": sorted(f["checkpoints"].keys()),
            "rows": len(f["timeseries/step"]),
            "checkpoints": checkpoints,
        }
    subprocess.run([str(BIN), "resume", str(part)], check=True, capture_output=True)
    return {"killed": killed, "out": out, "dir": d}


def test_killed_file_opens_with_its_newest_checkpoints_apart(run):
    k = run["killed"]
    assert k["status"] == "running"
    # The running file holds no checkpoint; the newest three (of 0, 1000, 2000, 3000
    # and maybe 4000, if the kill landed after a fourth) are files of their own.
    assert k["in_file"] == []
    steps = [c["step"] for c in k["checkpoints"]]
    # Besides the newest three, the newest one synced to the disk (one every 10 s:
    # the first, in a run this short) may be kept.
    assert len(steps) in (3, 4), steps
    assert steps[-3:] in ([1000, 2000, 3000], [2000, 3000, 4000]), steps
    for c in k["checkpoints"]:
        assert c["format"] == "granhet-checkpoint"
        assert c["complete"] == 1
        # Each carries every row up to it, to rebuild the run file from.
        assert c["stored_rows"] == c["rows"]
        assert {"pair_history", "pair_force"} <= set(c["state"]), c["state"]
    assert [c["rows"] for c in k["checkpoints"]] == sorted(c["rows"] for c in k["checkpoints"])
    # The run file holds exactly the rows up to the newest checkpoint.
    assert k["rows"] == k["checkpoints"][-1]["rows"]


def test_complete_file_layout(run):
    with h5py.File(run["out"], "r") as f:
        assert f.attrs["format"] == "granhet-biaxial"
        assert f.attrs["format_version"] == 4
        # A complete file keeps its final state only, not every checkpoint.
        assert len(f["checkpoints"]) == 1
        assert f.attrs["status"] == "complete"
        assert int(f.attrs["seed"]) == 5
        assert "seed = 5" in f.attrs["scene"]
        ts = f["timeseries"]
        n = len(ts["step"])
        for name in (
            "time",
            "axial_strain",
            "q",
            "p",
            "sigma_lateral",
            "coordination",
            "unbalanced_ratio",
            "kinetic_energy",
            "sliding_fraction",
            "inertial_number",
            "interior_xx",
            "interior_xy",
            "q_interior",
            "mechanical_coordination",
            "overlap_mean",
            "overlap_max",
            "porosity",
        ):
            assert ts[name].shape == (n,), name
        step = ts["step"][:]
        assert np.all(np.diff(step) > 0)
        ea = ts["axial_strain"][:]
        assert np.nanmax(ea) >= 0.02
        labels = [f["snapshots"][k].attrs["label"] for k in sorted(f["snapshots"])]
        assert labels == ["generated", "axial strain 0", "axial strain 0.01", "axial strain 0.02"]
        for k in f["snapshots"]:
            s = f["snapshots"][k]
            npart = s["particles/radius"].shape[0]
            assert s["particles/position"].shape == (npart, 2)
            assert s["particles/velocity"].shape == (npart, 2)
            m = s["contacts/i"].shape[0]
            for name, shape in (
                ("j", (m,)),
                ("kind", (m,)),
                ("point", (m, 2)),
                ("normal", (m, 2)),
                ("tangential_force", (m, 2)),
                ("history", (m, 2)),
                ("normal_force", (m,)),
            ):
                assert s["contacts"][name].shape == shape, name
            assert s["walls/force"].shape == (4, 2)


def test_wall_stresses_equal_wall_contact_forces(run):
    with h5py.File(run["out"], "r") as f:
        for k in f["snapshots"]:
            s = f["snapshots"][k]
            kind = s["contacts/kind"][:]
            j = s["contacts/j"][:]
            force = s["contacts/force"][:]
            point = s["walls/point"][:]
            normal = s["walls/normal"][:]
            width = point[3, 0] - point[2, 0]
            height = point[1, 1] - point[0, 1]
            length = [width, width, height, height]
            for w in range(4):
                on_wall = -force[(kind == 1) & (j == w)].sum(axis=0)  # force on the wall
                stress = -(on_wall @ normal[w]) / length[w]
                assert stress == pytest.approx(s["walls/stress"][w], rel=1e-9, abs=1e-6)


def test_xdmf_sidecar_points_at_snapshot_datasets(run):
    xdmf = run["out"].with_suffix(".xdmf")
    root = ET.parse(xdmf).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    with h5py.File(run["out"], "r") as f:
        assert len(grids) == len(f["snapshots"])
        for g in grids:
            for item in g.iter("DataItem"):
                fname, path = item.text.strip().split(":", 1)
                assert fname == run["out"].name
                dims = tuple(int(x) for x in item.attrib["Dimensions"].split())
                assert f[path].shape == dims
            snap = f["snapshots"][g.attrib["Name"]]
            t = float(g.find("Time").attrib["Value"])
            assert t == pytest.approx(snap.attrs["time"])
            info = {i.attrib["Name"]: i.attrib["Value"] for i in g.findall("Information")}
            assert info["label"] == snap.attrs["label"]
            assert int(info["step"]) == snap.attrs["step"]
            e = float(info["axial_strain"])
            assert (np.isnan(e) and np.isnan(snap.attrs["axial_strain"])) or e == snap.attrs[
                "axial_strain"
            ]
