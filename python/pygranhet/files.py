"""Run files of the ``granhet`` command (HDF5), read through the engine's own code."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pygranhet import _native


@dataclass(frozen=True)
class Snapshot:
    """One snapshot of a run: particles by id at a recorded strain."""

    name: str
    label: str
    step: int
    time: float
    phase: str
    axial_strain: float
    positions: NDArray[np.float64]
    radii: NDArray[np.float64]
    contacts: int


@dataclass(frozen=True)
class RunFile:
    """A run's file: the scene as TOML, the seed, the status (``complete`` or not),
    the time series by column, the snapshots and the steps of the checkpoints."""

    path: str
    scene: str
    seed: int
    status: str
    timeseries: dict[str, NDArray[np.float64]]
    snapshots: list[Snapshot]
    checkpoint_steps: NDArray[np.uint64]

    def snapshot(self, label: str) -> Snapshot:
        """The snapshot with this label."""
        for s in self.snapshots:
            if s.label == label:
                return s
        labels = ", ".join(s.label for s in self.snapshots)
        raise KeyError(f"no snapshot labelled {label!r} (there are: {labels})")


def open_run(path: str | os.PathLike[str]) -> RunFile:
    """Read a run file written by ``granhet biaxial`` / ``run`` (a complete ``.h5``
    or the ``.h5.part`` of a run that did not finish).

    Raises
    ------
    pygranhet.FileError
        When the file cannot be read; the message names the path.
    """
    p = os.fspath(path)
    if not isinstance(p, str):
        raise TypeError(f"`path` must be a str or path, got {type(path).__name__}")
    raw: dict[str, Any] = _native.read_run(p)
    snaps = [Snapshot(**s) for s in raw["snapshots"]]
    return RunFile(
        path=p,
        scene=raw["scene"],
        seed=raw["seed"],
        status=raw["status"],
        timeseries=raw["timeseries"],
        snapshots=snaps,
        checkpoint_steps=raw["checkpoint_steps"],
    )
