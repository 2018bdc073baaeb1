"""Opens a run's XDMF sidecar with VTK's XDMF reader, the reader ParaView uses for
``.xdmf`` files, and checks it against the HDF5 file it points into.

    python -m pip install vtk h5py
    python scripts/check_xdmf.py biaxial-seed1.xdmf

Checks: one time step per snapshot, at the snapshot times; each step has every
particle as a point at its position, with the ``radius``, ``velocity`` (padded by
the reader to 3 components, z = 0) and ``spin`` point arrays equal to the file's.
Exits non-zero, naming what differs, otherwise prints a one-line summary.
"""

from __future__ import annotations

import pathlib
import sys


def check(xdmf: pathlib.Path) -> str:
    import h5py
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonExecutionModel import (
        vtkStreamingDemandDrivenPipeline as Pipeline,
    )
    from vtkmodules.vtkIOXdmf2 import vtkXdmfReader

    h5 = xdmf.with_suffix(".h5")
    reader = vtkXdmfReader()
    reader.SetFileName(str(xdmf))
    reader.UpdateInformation()
    times = reader.GetOutputInformation(0).Get(Pipeline.TIME_STEPS()) or ()
    with h5py.File(h5, "r") as f:
        names = sorted(f["snapshots"].keys())
        if len(times) != len(names):
            raise AssertionError(f"{len(times)} time steps, {len(names)} snapshots")
        for t, name in zip(times, names, strict=True):
            snap = f["snapshots"][name]
            want_t = float(snap.attrs["time"])
            if not np.isclose(t, want_t, rtol=1e-12, atol=0.0):
                raise AssertionError(f"snapshot {name}: time {t} != {want_t}")
            reader.UpdateTimeStep(t)
            grid = reader.GetOutputDataObject(0)
            part = snap["particles"]
            pos = part["position"][:]
            got = vtk_to_numpy(grid.GetPoints().GetData())
            if got.shape != (len(pos), 3) or not np.array_equal(got[:, :2], pos):
                raise AssertionError(f"snapshot {name}: points differ from positions")
            data = grid.GetPointData()
            for field in ("radius", "velocity", "spin"):
                arr = data.GetArray(field)
                if arr is None:
                    raise AssertionError(f"snapshot {name}: no point array {field!r}")
                got = vtk_to_numpy(arr)
                want = part[field][:]
                if field == "velocity":
                    if got.shape != (len(want), 3) or np.any(got[:, 2] != 0.0):
                        raise AssertionError(f"snapshot {name}: velocity not padded")
                    got = got[:, :2]
                if not np.array_equal(got, want):
                    raise AssertionError(f"snapshot {name}: {field} differs")
    return f"{xdmf}: {len(times)} time steps, {len(pos)} points each, radius/velocity/spin OK"


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        print(check(pathlib.Path(argv[0])))
    except AssertionError as e:
        print(f"XDMF check failed: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
