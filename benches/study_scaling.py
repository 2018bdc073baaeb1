"""How a study scales with dask workers: the same 24-specimen study run on a
LocalCluster of 1 and of 2 worker processes (one engine thread each), alternated,
best of `--repeat`; the tables must be the same bit for bit. Writes
`docs/study-scaling.json`.

    python benches/study_scaling.py [--repeat 2]

A benchmark, not a test: run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

from pygranhet import study

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "study-scaling.json"

# 24 specimens of 361 disks (examples/small.toml's box) sheared to 5 %: about 2 s
# each on one core, so the cluster's start-up (about 2 s) is a small part of the
# whole (with 12 specimens, 27.6 s against 15.6 s: 1.77 times).
STUDY = {
    "name": "scaling",
    "seeds": [1, 2, 3, 4, 5, 6],
    "scene": {
        "specimen": {"width": 0.15, "height": 0.225},
        "test": {"final_strain": 0.05},
        "output": {"snapshot_strains": [0.0, 0.025, 0.05]},
    },
    "analysis": {"couple_stress": False},
    "family": [
        {"name": "random"},
        {"name": "friction", "key": "specimen.friction", "levels": [0.0, 0.3, 0.5]},
    ],
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    times: dict[int, list[float]] = {1: [], 2: []}
    tables: dict[int, bytes] = {}
    for _ in range(a.repeat):
        for n in (1, 2):
            d = Path(tempfile.mkdtemp())
            t0 = time.perf_counter()
            study.run(STUDY, d, workers=n)
            times[n].append(time.perf_counter() - t0)
            tables[n] = (d / study.RESULTS_CSV).read_bytes()
            shutil.rmtree(d)
    same = tables[1] == tables[2]
    best = {n: min(v) for n, v in times.items()}
    res = {
        "command": "python benches/study_scaling.py",
        "specimens": len(study.load(STUDY).specimens),
        "cores": os.cpu_count(),
        "seconds": times,
        "best": best,
        "speedup": best[1] / best[2],
        "tables_identical": same,
    }
    OUT.write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res, indent=1))
    if not same:
        raise SystemExit("the tables of 1 and 2 workers differ")


if __name__ == "__main__":
    main()
