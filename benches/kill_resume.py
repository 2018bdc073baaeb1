"""Crash safety of `granhet run` / `granhet resume` under SIGKILL at random moments.

Measures how often a run killed at a random moment can be resumed to a file equal
to an uninterrupted run's. A small biaxial scene (about 360 disks to 3 % axial
strain, the one of `tests/cli_resume.rs`) is run once uninterrupted as the reference,
timed (T). Each trial then starts the same run, SIGKILLs it after a uniform random
delay in [0, T] and, while the output is not complete, runs `granhet resume`, which
is itself killed again at a random moment with probability `--rekill`. A trial ends
when the run is complete (then its HDF5 file and XDMF sidecar are compared with the
reference's, every group, dataset and attribute bit for bit) or when a resume fails
with an error of its own (the file could not be resumed).

    python benches/kill_resume.py                                   # 100 trials
    python benches/kill_resume.py --trials 30 --checkpoint-interval 200 --keep

A lower `--checkpoint-interval` makes kills land inside checkpoint writes more often.
Writes a summary table to stdout and the measurements to `--json`
(target/kill_resume.json); exits with status 1 if any trial did not end with a file
identical to the reference. `first_difference` and `sidecar_difference` can be
imported to compare two run files.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: The name of every run file, so that the XDMF sidecars (which name their HDF5 file)
#: of the reference and of a trial can be compared as text.
NAME = "run.h5"
#: At most this many kills per trial; later resumes run to their end.
MAX_KILLS = 20


def scene_text(checkpoint_interval: int) -> str:
    """The scene of tests/cli_resume.rs with the given checkpoint interval."""
    return (
        "seed = 7\n[specimen]\nwidth = 0.15\nheight = 0.225\n"
        f"[test]\nfinal_strain = 0.03\n[output]\ncheckpoint_interval = {checkpoint_interval}\n"
    )


# --------------------------------------------------------------------------------------
# Comparing two run files


def _attr_value(value) -> tuple:
    """An attribute's value as something comparable: strings as strings, everything
    else as dtype, shape and bytes (so NaN equals the same NaN)."""
    if isinstance(value, bytes):
        return ("str", value.decode("utf-8", "replace"))
    if isinstance(value, str):
        return ("str", value)
    if isinstance(value, h5py.Empty):
        return ("empty", str(value.dtype))
    arr = np.asarray(value)
    if arr.dtype.kind in "OSU":
        items = [x.decode("utf-8", "replace") if isinstance(x, bytes) else str(x) for x in arr.flat]
        return ("str", arr.shape, items)
    return (arr.dtype.str, arr.shape, arr.tobytes())


def _show(value) -> str:
    s = repr(value)
    return s if len(s) <= 80 else s[:77] + "..."


def _attrs_difference(a, b, path: str) -> str | None:
    names_a, names_b = set(a.attrs.keys()), set(b.attrs.keys())
    for name in sorted(names_a | names_b):
        if name not in names_b:
            return f"{path}: attribute {name!r} missing in the second file"
        if name not in names_a:
            return f"{path}: attribute {name!r} only in the second file"
        va, vb = a.attrs[name], b.attrs[name]
        if _attr_value(va) != _attr_value(vb):
            return f"{path}: attribute {name!r} is {_show(va)} against {_show(vb)}"
    return None


def _dataset_difference(a: h5py.Dataset, b: h5py.Dataset, path: str) -> str | None:
    if a.dtype != b.dtype:
        return f"{path}: dtype {a.dtype} against {b.dtype}"
    if a.shape != b.shape:
        return f"{path}: shape {a.shape} against {b.shape}"
    if a.shape is None:  # null dataspace
        return None
    if h5py.check_string_dtype(a.dtype) is not None:
        sa, sb = a.asstr()[()], b.asstr()[()]
        if np.asarray(sa).tolist() != np.asarray(sb).tolist():
            return f"{path}: strings differ"
        return None
    va, vb = np.asarray(a[()]), np.asarray(b[()])
    ba, bb = va.tobytes(), vb.tobytes()
    if ba == bb:
        return None
    # The first element whose bytes differ, for the report.
    size = max(va.dtype.itemsize, 1)
    ea = np.frombuffer(ba, np.uint8).reshape(-1, size)
    eb = np.frombuffer(bb, np.uint8).reshape(-1, size)
    k = int(np.flatnonzero((ea != eb).any(axis=1))[0])
    index = np.unravel_index(k, va.shape) if va.shape else ()
    return (
        f"{path}: values differ, first at {tuple(int(i) for i in index)}: "
        f"{_show(va[index])} against {_show(vb[index])}"
    )


def _object_difference(a, b, path: str) -> str | None:
    group_a, group_b = isinstance(a, h5py.Group), isinstance(b, h5py.Group)
    if group_a != group_b:
        kind = {True: "group", False: "dataset"}
        return f"{path}: {kind[group_a]} against {kind[group_b]}"
    diff = _attrs_difference(a, b, path)
    if diff is not None:
        return diff
    if not group_a:
        return _dataset_difference(a, b, path)
    names_a, names_b = set(a.keys()), set(b.keys())
    for name in sorted(names_a | names_b):
        child = f"{path.rstrip('/')}/{name}"
        if name not in names_b:
            return f"{child}: missing in the second file"
        if name not in names_a:
            return f"{child}: only in the second file"
        diff = _object_difference(a[name], b[name], child)
        if diff is not None:
            return diff
    return None


def first_difference(a: Path | str, b: Path | str) -> str | None:
    """The first difference between two HDF5 files (path and what), or None when every
    group, dataset (dtype, shape, bytes) and attribute (name and value) is identical.
    Groups are walked recursively in name order."""
    try:
        with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
            return _object_difference(fa, fb, "/")
    except (OSError, KeyError, RuntimeError) as e:
        return f"cannot read: {e}"


def sidecar_difference(a: Path | str, b: Path | str) -> str | None:
    """The first difference between two XDMF sidecars as text, or None."""
    a, b = Path(a), Path(b)
    for p in (a, b):
        if not p.exists():
            return f"{p.name}: sidecar missing"
    lines_a = a.read_text().splitlines()
    lines_b = b.read_text().splitlines()
    for i, (la, lb) in enumerate(zip(lines_a, lines_b, strict=False)):
        if la != lb:
            return f"sidecar line {i + 1}: {_show(la.strip())} against {_show(lb.strip())}"
    if len(lines_a) != len(lines_b):
        return f"sidecar has {len(lines_a)} lines against {len(lines_b)}"
    return None


# --------------------------------------------------------------------------------------
# Running and killing


def error_line(stderr: Path) -> str:
    """The error a failed granhet process gave: its first `error` line (the first
    lines of a resume say what it resumes), else its last line."""
    lines = [x.strip() for x in stderr.read_text(errors="replace").splitlines() if x.strip()]
    for line in lines:
        if line.lower().startswith("error"):
            return line
    return lines[-1] if lines else "(no message)"


def last_checkpoint(stderr: Path) -> str | None:
    """The last `checkpoint k at step s` line a process printed."""
    lines = [
        x for x in stderr.read_text(errors="replace").splitlines() if x.startswith("checkpoint")
    ]
    return lines[-1].strip() if lines else None


def launch(args: list[str], stderr: Path, delay: float | None) -> tuple[int, bool, float]:
    """Runs `args`, SIGKILLed after `delay` seconds if given and still running.
    Returns the exit code, whether our kill ended it and the wall time."""
    start = time.perf_counter()
    with open(stderr, "w") as err:
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=err)
        try:
            p.wait(timeout=delay)
        except subprocess.TimeoutExpired:
            p.send_signal(signal.SIGKILL)  # does nothing if it has just ended
            p.wait()
    return p.returncode, p.returncode == -signal.SIGKILL, time.perf_counter() - start


def trial(
    number: int,
    base: list[str],
    scene: Path,
    work: Path,
    reference: Path,
    period: float,
    rekill: float,
    rng: random.Random,
) -> dict:
    """One trial: a run killed at a random moment, resumed (and maybe killed again)
    until it completes or a resume fails; then compared with the reference."""
    out = work / NAME
    part = work / (NAME + ".part")
    kill_time = rng.uniform(0.0, period)
    rec: dict = {
        "trial": number,
        "kill_time": round(kill_time, 4),
        "kills": 0,
        "killed_at": [],
        "resumes": 0,
        "resumes_ok": True,
        "restarts": 0,
        "error": None,
        "completed": False,
        "identical": False,
        "difference": None,
    }
    step = 0
    args = base + ["run", str(scene), "-o", str(out)]
    delay: float | None = kill_time
    while True:
        step += 1
        stderr = work / f"stderr-{step:02d}.txt"
        code, killed, _ = launch(args, stderr, delay)
        if killed:
            rec["kills"] += 1
            rec["killed_at"].append(last_checkpoint(stderr) or "before checkpoint 1")
        elif code != 0:
            # Without the temporary directory, so that equal errors read equal.
            rec["error"] = error_line(stderr).replace(f"{work}{os.sep}", "")
            if args[len(base)] == "resume":
                rec["resumes_ok"] = False
            break
        if out.exists() and not part.exists():
            rec["completed"] = True
            break
        if part.exists():
            rec["resumes"] += 1
            args = base + ["resume", str(part)]
        else:
            # Killed before it created its file: there is nothing to resume, so the
            # run is started again (as a user would).
            rec["restarts"] += 1
            args = base + ["run", str(scene), "-o", str(out), "--force"]
        kill_again = rec["kills"] < MAX_KILLS and rng.random() < rekill
        delay = rng.uniform(0.0, period) if kill_again else None
    if rec["completed"]:
        diff = first_difference(reference, out)
        if diff is None:
            diff = sidecar_difference(reference.with_suffix(".xdmf"), out.with_suffix(".xdmf"))
        rec["difference"] = diff
        rec["identical"] = diff is None
    return rec


# --------------------------------------------------------------------------------------
# Reporting


def summary_table(records: list[dict]) -> str:
    head = f"{'trial':>5} {'kill s':>7} {'kills':>5} {'resumes':>7}  {'result':<10} detail"
    rows = [head, "-" * len(head)]
    for r in records:
        if r["identical"]:
            result, detail = "identical", ""
        elif r["completed"]:
            result, detail = "MISMATCH", r["difference"]
        else:
            result, detail = "FAILED", str(r["error"])
            if r["killed_at"]:
                detail = f"killed after {r['killed_at'][-1]}; {detail}"
        rows.append(
            f"{r['trial']:>5} {r['kill_time']:>7.3f} {r['kills']:>5} {r['resumes']:>7}  "
            f"{result:<10} {detail}".rstrip()
        )
    return "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1, help="seed of the kill times")
    ap.add_argument("--rekill", type=float, default=0.3, help="chance a resume is killed too")
    ap.add_argument("--checkpoint-interval", type=int, default=1000, help="steps")
    ap.add_argument("--granhet", type=Path, default=ROOT / "target" / "release" / "granhet")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", type=Path, default=ROOT / "target" / "kill_resume.json")
    ap.add_argument(
        "--keep",
        action="store_true",
        help="keep failing trials' files in target/kill_resume/",
    )
    opts = ap.parse_args()
    granhet = opts.granhet.resolve()
    if not granhet.exists():
        raise SystemExit(f"no granhet binary at {opts.granhet}")
    base = [str(granhet), "--threads", str(opts.threads)]
    keep_dir = ROOT / "target" / "kill_resume"
    rng = random.Random(opts.seed)
    began = time.perf_counter()
    records = []
    with tempfile.TemporaryDirectory(prefix="kill_resume-") as tmp:
        tmp = Path(tmp)
        scene = tmp / "scene.toml"
        scene.write_text(scene_text(opts.checkpoint_interval))
        ref_dir = tmp / "reference"
        ref_dir.mkdir()
        reference = ref_dir / NAME
        code, _, period = launch(
            base + ["run", str(scene), "-o", str(reference)], ref_dir / "stderr.txt", None
        )
        if code != 0:
            raise SystemExit(f"the reference run failed: {error_line(ref_dir / 'stderr.txt')}")
        print(f"reference run: {period:.2f} s; {opts.trials} trials", file=sys.stderr)
        if opts.keep and keep_dir.exists():
            shutil.rmtree(keep_dir)
        for n in range(1, opts.trials + 1):
            work = tmp / f"trial-{n:03d}"
            work.mkdir()
            rec = trial(n, base, scene, work, reference, period, opts.rekill, rng)
            records.append(rec)
            status = "identical" if rec["identical"] else rec["difference"] or rec["error"]
            print(
                f"trial {n}/{opts.trials}: {rec['kills']} kills, {status}",
                file=sys.stderr,
                flush=True,
            )
            if opts.keep and not rec["identical"]:
                keep_dir.mkdir(parents=True, exist_ok=True)
                shutil.copy(scene, work / "scene.toml")
                shutil.move(str(work), keep_dir / work.name)
            else:
                shutil.rmtree(work)
        if opts.keep and keep_dir.exists():
            shutil.copytree(ref_dir, keep_dir / "reference")
    wall = time.perf_counter() - began
    identical = sum(r["identical"] for r in records)
    failed = [r for r in records if not r["completed"]]
    mismatched = [r for r in records if r["completed"] and not r["identical"]]
    print(summary_table(records))
    print()
    print(f"trials                    {len(records)}")
    print(f"completed and identical   {identical}")
    print(f"failed (unresumable)      {len(failed)}")
    print(f"completed but different   {len(mismatched)}")
    print(f"kills                     {sum(r['kills'] for r in records)}")
    print(f"trials never killed       {sum(r['kills'] == 0 for r in records)}")
    print(f"reference run             {period:.2f} s")
    print(f"wall time                 {wall:.1f} s")
    messages: dict[str, int] = {}
    for r in failed:
        messages[r["error"]] = messages.get(r["error"], 0) + 1
    for message, count in sorted(messages.items(), key=lambda kv: -kv[1]):
        print(f"  {count} x {message}")
    result = {
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "host": platform.node(),
        "granhet": str(opts.granhet),
        "threads": opts.threads,
        "seed": opts.seed,
        "rekill": opts.rekill,
        "checkpoint_interval": opts.checkpoint_interval,
        "reference_seconds": round(period, 3),
        "trials": len(records),
        "kills": sum(r["kills"] for r in records),
        "never_killed": sum(r["kills"] == 0 for r in records),
        "identical": identical,
        "failed_resumes": len(failed),
        "failures": [
            {"trial": r["trial"], "killed_at": r["killed_at"][-1:], "error": r["error"]}
            for r in failed
        ],
        "mismatches": [{"trial": r["trial"], "difference": r["difference"]} for r in mismatched],
        "wall_seconds": round(wall, 1),
        "records": records,
    }
    opts.json.parent.mkdir(parents=True, exist_ok=True)
    opts.json.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {opts.json}", file=sys.stderr)
    return 0 if identical == len(records) else 1


if __name__ == "__main__":
    sys.exit(main())
