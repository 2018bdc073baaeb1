"""LAMMPS files: ``dump custom`` text files read and ``atom_style sphere`` data files
written, in Rust (``dem_core::io::lammps``); this module validates and converts."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pygranhet import _native
from pygranhet._convert import as_points

Box = tuple[tuple[float, float], tuple[float, float]]


def read_lammps_dump(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Read every frame of a LAMMPS ``dump custom`` text file.

    Each frame's header holds ``ITEM: TIMESTEP``, ``ITEM: NUMBER OF ATOMS``,
    ``ITEM: BOX BOUNDS`` (an orthogonal box; triclinic is refused) and ``ITEM: ATOMS``
    naming the columns in any order (``ITEM: TIME`` and ``ITEM: UNITS`` are read too).
    Required columns: ``id``, ``radius`` or ``diameter``, ``x y`` (or ``xu yu``, or
    the scaled ``xs ys``); optional ``vx vy`` and ``fx fy``; every other column is
    kept by name. A malformed file raises :class:`pygranhet.FileError` naming the
    line and what is wrong there; a header's atom count is checked against the lines
    the file holds before anything is allocated.

    Parameters
    ----------
    path : str or os.PathLike
        The dump file.

    Returns
    -------
    list of dict
        One dict per frame, in file order, its atoms sorted by id:

        - ``timestep`` (int), ``time`` (float, or None without ``ITEM: TIME``);
        - ``box``: ``(3, 2)`` float array, ``[lo, hi]`` along x, y, z (m);
        - ``boundary``: the header's boundary flags per axis (e.g. ``["pp", "pp",
          "pp"]``; empty when the header has none);
        - ``ids``: ``(N,)`` int64; ``radii``: ``(N,)`` (m; half the ``diameter``
          column when the dump has that); ``positions``: ``(N, 2)`` (m);
        - ``velocities``, ``forces``: ``(N, 2)`` arrays, or None when the dump
          lacks the columns;
        - ``columns``: dict of the other columns (``(N,)`` float arrays by name,
          e.g. ``mass``, ``omegaz``, ``z``).

    Examples
    --------
    >>> import os, tempfile
    >>> import pygranhet
    >>> text = '''ITEM: TIMESTEP
    ... 500
    ... ITEM: NUMBER OF ATOMS
    ... 2
    ... ITEM: BOX BOUNDS pp pp pp
    ... 0 1
    ... 0 1
    ... -0.5 0.5
    ... ITEM: ATOMS y id diameter x vx vy mass
    ... 0.25 2 0.1 0.5 1 0 3.5
    ... 0.75 1 0.2 0.5 0 -1 7
    ... '''
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = os.path.join(d, "frames.dump")
    ...     with open(path, "w") as f:
    ...         _ = f.write(text)
    ...     frames = pygranhet.read_lammps_dump(path)
    >>> f = frames[0]
    >>> f["timestep"], f["ids"].tolist(), f["radii"].tolist()
    (500, [1, 2], [0.1, 0.05])
    >>> f["positions"].tolist(), f["columns"]["mass"].tolist()
    ([[0.5, 0.75], [0.5, 0.25]], [7.0, 3.5])
    >>> f["forces"] is None
    True
    """
    name = _path("path", path)
    frames: list[dict[str, Any]] = _native.read_lammps_dump(name)
    return frames


def write_lammps_data(
    path: str | os.PathLike[str],
    positions: ArrayLike,
    radii: ArrayLike,
    box: Box,
    *,
    density: ArrayLike,
    velocities: ArrayLike | None = None,
    spins: ArrayLike | None = None,
    title: str = "granhet packing",
) -> None:
    """Write a 2D packing as a LAMMPS data file (``atom_style sphere``).

    Atom ``k`` gets id ``k + 1`` and type 1; the file has the ``Atoms # sphere``
    section (``id type diameter density x y z``, z = 0) and, when velocities or
    spins are given, a ``Velocities`` section (``id vx vy vz wx wy wz``). Every float
    is written in its shortest round-trip form, so LAMMPS reads the same bits. Read
    it with ``dimension 2``, ``atom_style sphere`` and ``read_data``.

    The density column is written as given. LAMMPS (29 Sep 2021) gives a sphere atom
    the mass of a ball, ``4/3 pi r^3 density``, also in 2D; for disks of density
    ``rho`` and thickness ``t`` (mass ``pi r^2 rho t``, granhet's) pass
    ``density = 3 * rho * t / (4 * radii)``.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (replaced if it exists).
    positions : array_like, shape (N, 2)
        Disk centres, m, inside ``box``.
    radii : array_like, shape (N,) or float
        Radii, m, > 0 (written as diameters).
    box : ((xlo, xhi), (ylo, yhi))
        The simulation box, m, ``lo < hi``; z spans ``[-0.5, 0.5]``.
    density : array_like, shape (N,) or float
        The data file's density column, kg/m^3, > 0 (see above).
    velocities : array_like, shape (N, 2), optional
        Velocities, m/s.
    spins : array_like, shape (N,), optional
        Angular velocities about z, rad/s.
    title : str
        The file's first line (one line).

    Raises
    ------
    TypeError, ValueError
        For arguments of the wrong type or shape, or out of range (naming the
        argument); nothing is written.
    pygranhet.FileError
        When the file cannot be written.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> import pygranhet
    >>> pos = np.array([[0.01, 0.01], [0.025, 0.01]])
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = os.path.join(d, "data.packing")
    ...     pygranhet.write_lammps_data(path, pos, 0.005, ((0.0, 0.04), (0.0, 0.02)),
    ...                                 density=3 * 2650 * 1.0 / (4 * 0.005))
    ...     lines = open(path).read().splitlines()
    >>> lines[2], lines[5], lines[11]
    ('2 atoms', '0.0 0.04 xlo xhi', '1 1 0.01 397500.0 0.01 0.01 0')
    """
    name = _path("path", path)
    pos = as_points("positions", positions)
    n = pos.shape[0]
    if not np.all(np.isfinite(pos)):
        raise ValueError("`positions` must be finite")
    rad = _per_atom("radii", radii, n)
    if not np.all(np.isfinite(rad) & (rad > 0)):
        raise ValueError("`radii` must be finite and > 0")
    rho = _per_atom("density", density, n)
    if not np.all(np.isfinite(rho) & (rho > 0)):
        raise ValueError("`density` must be finite and > 0")
    bounds = _box(box)
    for axis, (lo, hi) in zip("xy", bounds, strict=True):
        col = pos[:, 0 if axis == "x" else 1]
        outside = np.flatnonzero((col < lo) | (col > hi))
        if outside.size:
            k = int(outside[0])
            raise ValueError(
                f"`positions`: atom {k} has {axis} = {col[k]}, outside the box [{lo}, {hi}]"
            )
    vel = None
    if velocities is not None:
        vel = as_points("velocities", velocities)
        if vel.shape != pos.shape:
            raise ValueError(
                f"`velocities` must have shape {pos.shape} to match `positions`, got {vel.shape}"
            )
        if not np.all(np.isfinite(vel)):
            raise ValueError("`velocities` must be finite")
    spin = None
    if spins is not None:
        spin = _per_atom("spins", spins, n, scalar=False)
        if not np.all(np.isfinite(spin)):
            raise ValueError("`spins` must be finite")
    if not isinstance(title, str):
        raise TypeError(f"`title` must be a str, got {type(title).__name__}")
    if "\n" in title or "\r" in title:
        raise ValueError("`title` must be one line")
    _native.write_lammps_data(name, pos, rad, bounds, rho, velocities=vel, spins=spin, title=title)


def _path(name: str, value: object) -> str:
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"`{name}` must be a str or os.PathLike, got {type(value).__name__}")
    path = os.fspath(value)
    if not isinstance(path, str):
        raise TypeError(f"`{name}` must name a file by a str path, got bytes")
    return path


def _per_atom(name: str, value: ArrayLike, n: int, *, scalar: bool = True) -> NDArray[np.float64]:
    arr = np.asarray(value)
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"`{name}` must be numeric, got dtype {arr.dtype}")
    arr = np.asarray(arr, dtype=np.float64)
    if arr.ndim == 0 and scalar:
        arr = np.full(n, float(arr))
    arr = np.ascontiguousarray(arr)
    if arr.shape != (n,):
        one = " or a number" if scalar else ""
        raise ValueError(
            f"`{name}` must have shape ({n},){one} to match `positions`, got {arr.shape}"
        )
    return arr


def _box(value: object) -> Box:
    shape = "`box` must be ((xlo, xhi), (ylo, yhi))"
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list, np.ndarray)):
        raise TypeError(f"{shape}, got {value!r}")
    if len(value) != 2:
        raise TypeError(f"{shape}, got {value!r}")
    axes = []
    for axis, interval in zip("xy", value, strict=True):
        try:
            lo, hi = (float(v) for v in interval)
        except (TypeError, ValueError):
            raise TypeError(f"{shape}; its {axis} entry is {interval!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(f"`box`: the {axis} interval ({lo}, {hi}) must be finite with lo < hi")
        axes.append((lo, hi))
    return (axes[0], axes[1])
