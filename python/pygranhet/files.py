"""Run files of the ``granhet`` command (HDF5), read through the engine's own code."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pygranhet import _native


@dataclass(frozen=True, repr=False)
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

    def __repr__(self) -> str:
        return (
            f"Snapshot({self.name!r}, label={self.label!r}, phase={self.phase!r}, "
            f"step={self.step}, axial_strain={self.axial_strain:.6g}, "
            f"particles={self.radii.size}, contacts={self.contacts})"
        )


@dataclass(frozen=True, repr=False)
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

    def __repr__(self) -> str:
        rows = len(next(iter(self.timeseries.values()), ()))
        n = self.snapshots[0].radii.size if self.snapshots else 0
        return (
            f"RunFile({self.path!r}, status={self.status!r}, seed={self.seed}, "
            f"particles={n}, rows={rows}, snapshots={len(self.snapshots)})"
        )

    @property
    def phases(self) -> list[str]:
        """The phase of every time-series row by name (``timeseries['phase']`` holds
        their codes, indices into :data:`pygranhet._native.PHASES`)."""
        return [_native.PHASES[int(c)] for c in self.timeseries["phase"]]

    def snapshot(
        self,
        label: str | None = None,
        *,
        name: str | None = None,
        strain: float | None = None,
        exact: bool = False,
    ) -> Snapshot:
        """One snapshot: by its ``label``, by its stored ``name``, or the snapshot of
        the shearing nearest to axial ``strain``; with ``exact``, only the snapshot
        asked for at that strain (``output.snapshot_strains``; it is taken at the first
        step past it, so its recorded ``axial_strain`` exceeds it by up to a step's
        increment). Exactly one of the three is given."""
        given = [
            k for k, v in (("label", label), ("name", name), ("strain", strain)) if v is not None
        ]
        if len(given) != 1:
            raise TypeError(f"give exactly one of `label`, `name`, `strain`; got {given or 'none'}")
        if strain is not None:
            shear = self.shear_snapshots()
            if not shear:
                raise KeyError(f"{self.path} has no snapshot of the shearing")
            if exact:
                prefix = "axial strain "
                for s in shear:
                    if s.label.startswith(prefix) and float(s.label[len(prefix) :]) == float(
                        strain
                    ):
                        return s
                have = ", ".join(
                    s.label[len(prefix) :] for s in shear if s.label.startswith(prefix)
                )
                raise KeyError(f"no snapshot at axial strain {strain!r} (there are: {have})")
            return min(shear, key=lambda s: abs(s.axial_strain - float(strain)))
        key, want = ("label", label) if label is not None else ("name", name)
        for s in self.snapshots:
            if getattr(s, key) == want:
                return s
        have = ", ".join(getattr(s, key) for s in self.snapshots)
        what = "labelled" if key == "label" else "named"
        raise KeyError(f"no snapshot {what} {want!r} (there are: {have})")

    def _snapshot(self, snapshot: Snapshot | str) -> Snapshot:
        if isinstance(snapshot, Snapshot):
            return snapshot
        if isinstance(snapshot, str):
            return self.snapshot(snapshot)
        raise TypeError(f"`snapshot` must be a Snapshot or a label, got {type(snapshot).__name__}")

    def shear_snapshots(self) -> list[Snapshot]:
        """The snapshots of the shearing, from the first one taken in the ``shear``
        phase (the reference state, at zero axial strain, when 0 is in
        ``output.snapshot_strains``, as it is by default) to the last (``done``)."""
        for k, s in enumerate(self.snapshots):
            if s.phase == "shear":
                return [t for t in self.snapshots[k:] if t.phase in ("shear", "done")]
        return []

    def shear_rows(self) -> dict[str, NDArray[np.float64]]:
        """The time series restricted to the rows of the shearing (phases ``shear``
        and ``done``), by column."""
        codes = [_native.PHASES.index(p) for p in ("shear", "done")]
        keep = np.isin(self.timeseries["phase"], codes)
        return {k: v[keep] for k, v in self.timeseries.items()}

    def plot(self, axes: Any = None, peak: Any = True, color: str = "k") -> Any:
        """The run's shearing in two panels sharing the axial strain: the deviator
        stress ``q`` (kPa) above and the volumetric strain below, both against the
        axial strain in percent, from the time series' columns ``axial_strain``,
        ``q`` and ``volumetric_strain`` over :meth:`shear_rows`. The series is
        compression positive: ``volumetric_strain < 0`` is dilation. With ``peak``
        (True: :class:`~pygranhet.analysis.FirstPeak` with its defaults; or a
        ``FirstPeak`` to compute with its own parameters; False: none) the first peak,
        when there is one, and the global peak are marked on both panels. ``axes`` is
        two Axes (made, stacked, when None). Returns the two Axes.

        Raises
        ------
        ValueError
            The run has no rows of the shearing (a run stopped before it).
        """
        import matplotlib.pyplot as plt

        from pygranhet.analysis import LABELS, FirstPeak

        rows = self.shear_rows()
        e, q, ev = rows["axial_strain"], rows["q"], rows["volumetric_strain"]
        if e.size < 2:
            raise ValueError(f"{self.path} has no rows of the shearing to plot")
        if axes is None:
            _, axes = plt.subplots(2, 1, sharex=True, figsize=(6.0, 6.0), layout="constrained")
        if len(axes) != 2:
            raise ValueError("`axes` must be two Axes (q, volumetric strain)")
        ax_q, ax_v = axes
        ax_q.plot(100 * e, q / 1e3, color=color, lw=1.2)
        ax_v.plot(100 * e, 100 * ev, color=color, lw=1.2)
        ax_v.axhline(0.0, color="0.6", lw=0.8, zorder=0)
        if peak is not False and peak is not None:
            finder = FirstPeak() if peak is True else peak
            if not isinstance(finder, FirstPeak):
                raise TypeError(f"`peak` must be a bool or a FirstPeak, got {peak!r}")
            finder.compute(e, q, volumetric=ev)
            marks = [("s", "C0", "global peak", finder.global_strain, finder.global_stress)]
            first = finder.first
            if first is not None:
                marks.insert(0, ("o", "C3", "first peak", first["strain"], first["stress"]))
            for marker, c, name, ep, qp in marks:
                text = f"{name}: {qp / 1e3:.1f} kPa at {100 * ep:.2f} %"
                ax_q.plot(100 * ep, qp / 1e3, marker, color=c, mfc="none", mew=1.5, label=text)
                ax_v.plot(100 * ep, 100 * np.interp(ep, e, ev), marker, color=c, mfc="none")
            ax_q.legend(fontsize="small", loc="lower right")
        ax_q.set_ylabel(LABELS["q"])
        ax_v.set_ylabel(LABELS["volumetric_strain"] + ", compression $+$")
        ax_v.set_xlabel(LABELS["axial_strain"])
        ax_q.set_title(f"{os.path.basename(self.path)}: seed {self.seed}", fontsize="medium")
        return axes

    def arrays(self, snapshot: Snapshot | str) -> dict[str, Any]:
        """What a snapshot holds besides positions and radii, read from the file:
        ``velocities``, ``spins``, ``walls`` (``point``, ``normal`` into the specimen,
        ``force``, ``stress``) and ``contacts`` with the keys of
        :meth:`pygranhet.Simulation.contacts` (disk–disk ``pairs``, ``points``,
        ``forces`` on the first particle, ``normal_force``, ``overlap``, ``images``
        (periodic image shifts, zero in the biaxial test's box); disk–wall
        ``wall_particles``, ``wall_index``, ``wall_points``, ``wall_forces``)."""
        s = self._snapshot(snapshot)
        return _native.read_snapshot(self.path, s.name)

    def contacts(self, snapshot: Snapshot | str) -> dict[str, NDArray[Any]]:
        """The contacts of a snapshot, as :meth:`arrays` gives them; the analyses
        (``RegionStress``, ``ForceChains``, ``CoupleStressSize``) take this dict."""
        return self.arrays(snapshot)["contacts"]

    def box(self, snapshot: Snapshot | str) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((xmin, ymin), (xmax, ymax))`` of the four walls of a snapshot (the
        biaxial test's axis-aligned walls, found by their normals)."""
        walls = self.arrays(snapshot)["walls"]
        sides: dict[tuple[int, int], float] = {}
        for (px, py), (nx, ny) in zip(walls["point"], walls["normal"], strict=True):
            key = (int(round(nx)), int(round(ny)))
            if abs(nx - key[0]) > 1e-9 or abs(ny - key[1]) > 1e-9 or key in sides:
                raise ValueError(f"the walls of {self.path} are not the biaxial test's box")
            sides[key] = float(px) if key[0] != 0 else float(py)
        try:
            return (sides[(1, 0)], sides[(0, 1)]), (sides[(-1, 0)], sides[(0, -1)])
        except KeyError:
            raise ValueError(f"the walls of {self.path} are not the biaxial test's box") from None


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
