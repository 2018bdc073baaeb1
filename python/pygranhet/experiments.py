"""The experiments of the ``granhet`` command, run from Python."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from pygranhet import _native

Progress = Callable[[int, str, float, float], object]


#: The progress bar's share of each stage of a run, in percent of the bar (from, to):
#: the generation (phases ``expand`` and ``settle``), the consolidation
#: (``consolidate`` and ``equilibrate``) and the shearing (``shear``); ``done`` is 100.
BAR_SHARES: dict[str, tuple[float, float]] = {
    "generation": (0.0, 20.0),
    "consolidation": (20.0, 30.0),
    "shear": (30.0, 100.0),
}
_STAGES = {
    "expand": "generation",
    "settle": "generation",
    "consolidate": "consolidation",
    "equilibrate": "consolidation",
    "shear": "shear",
}
#: Steps at which a phase of unknown length (settling, consolidation) has covered
#: half of what is left of its share of the bar [choice: the 361-disk scene of
#: examples/small.toml settles in about 6,000 steps and consolidates in 11,000].
BAR_HALF_STEPS = 10_000


def _bar_position(
    position: float,
    started: dict[str, tuple[int, float]],
    step: int,
    phase: str,
    strain: float,
    final_strain: float,
    expand_steps: int,
) -> float:
    """Where the bar stands after a report, never behind ``position``: the expansion
    by steps against its known length (the first half of the generation's share);
    the settling and the consolidation, whose lengths are not known in advance, from
    where the bar stood when they began towards the end of their share, half of the
    way after :data:`BAR_HALF_STEPS` steps (``k / (k + BAR_HALF_STEPS)`` after k);
    the shearing by axial strain against the final strain; 100 when ``done``."""
    if phase == "done":
        return 100.0
    stage = _STAGES.get(phase)
    if stage is None:
        return position
    lo, hi = BAR_SHARES[stage]
    if stage == "shear":
        at = lo + (hi - lo) * min(max(strain / final_strain, 0.0), 1.0)
    elif phase == "expand":
        at = lo + 0.5 * (hi - lo) * min(step / max(expand_steps, 1), 1.0)
    else:
        k0, p0 = started.setdefault(phase, (step, max(position, lo)))
        k = max(step - k0, 0)
        at = p0 + (hi - p0) * k / (k + BAR_HALF_STEPS)
    return min(max(position, at), 100.0)


def _tqdm_progress(
    final_strain_hint: float = 0.15, expand_steps: int = 1000
) -> tuple[Progress, Callable[[], None]]:
    """A tqdm bar over the whole run (:data:`BAR_SHARES`, :func:`_bar_position`):
    ``final_strain_hint`` is the scene's final strain, ``expand_steps`` the length of
    its expansion (``specimen.expansion_stages * specimen.stage_steps``)."""
    from tqdm.auto import tqdm

    bar = tqdm(total=100.0, unit="%", bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} % {postfix}")
    started: dict[str, tuple[int, float]] = {}

    def update(step: int, phase: str, strain: float, q: float) -> None:
        bar.n = _bar_position(bar.n, started, step, phase, strain, final_strain_hint, expand_steps)
        if phase == "shear":
            bar.set_postfix_str(f"strain {100 * strain:.2f} %, q {q / 1e3:.1f} kPa", refresh=False)
        else:
            bar.set_postfix_str(f"{phase}, step {step}", refresh=False)
        bar.refresh()

    return update, bar.close


def _bar_hints(scene: str | None, **resolve: Any) -> tuple[float, int]:
    """The final strain and the expansion's length in steps of a scene resolved as
    the run resolves it (the preset, the accuracy, the overrides: ``resolve`` are
    :func:`_native.resolve_scene`'s arguments), for the bar; the preset's when it
    cannot be read (the run reports a bad scene itself)."""
    import tomllib

    try:
        resolved = _native.resolve_scene(scene=scene, **resolve)
        spec = tomllib.loads(resolved)["specimen"]
        expand = int(spec["expansion_stages"]) * max(int(spec["stage_steps"]), 1)
    except Exception:  # the run itself reports what is wrong with the scene
        return _final_strain(scene), 1000
    return _final_strain(resolved), expand


def _run_scene(path: str | os.PathLike[str]) -> str | None:
    """The scene stored in the interrupted run ``path`` (or its ``.part``), or None."""
    from pygranhet.files import open_run

    for p in (os.fspath(path), os.fspath(path) + ".part"):
        if os.path.exists(p):
            try:
                return open_run(p).scene
            except Exception:  # resume reports a damaged file itself
                return None
    return None


def _final_strain(scene: str | None) -> float:
    """The scene's final axial strain, for the progress bar (the preset's 0.15 when
    the scene does not say; an unreadable scene is reported by the run itself)."""
    import tomllib

    try:
        value = tomllib.loads(scene or "").get("test", {}).get("final_strain", 0.15)
        return float(value) if float(value) > 0 else 0.15
    except (tomllib.TOMLDecodeError, AttributeError, TypeError, ValueError):
        return 0.15


def biaxial(
    output: str | os.PathLike[str],
    *,
    scene: str | os.PathLike[str] | None = None,
    seed: int | None = None,
    rate: float | None = None,
    accuracy: str | None = None,
    overrides: Mapping[str, float | int | str | bool] | None = None,
    force: bool = False,
    progress: bool | Progress = True,
    every: int = 1000,
    specimen: Any = None,
    box: Any = None,
) -> dict[str, Any]:
    """Run the biaxial test into the HDF5 file ``output``: the paper's preset, or
    the TOML ``scene`` file, with optional ``seed`` and axial strain ``rate`` (1/s).
    ``accuracy`` (``"fast"``, ``"default"`` or ``"accurate"``, see
    docs/speed-accuracy.md) replaces the scene's preset; keys the scene gives
    explicitly still win. ``overrides`` sets scene keys by their dotted names, as
    ``granhet --set`` does, after the scene and the preset and before ``seed`` and
    ``rate``: ``overrides={"test.shear_damping": 0.1, "test.shear_damping_frame":
    "absolute", "material.thickness": 0.01}``; a bad key or value raises
    :class:`~pygranhet.SceneError` naming it.

    The GIL is released while the engine runs. ``progress`` is True (a tqdm bar,
    when tqdm is installed, over the whole run: generation 0–20 %, consolidation
    20–30 %, shearing 30–100 % by axial strain against the final strain, 100 % when
    the run is complete; see :data:`BAR_SHARES`), False, or a callable ``f(step,
    phase, axial_strain, q)`` called every ``every`` steps. Ctrl-C, or an exception
    from the callable, stops the run after a checkpoint and is re-raised; ``granhet
    resume`` continues the ``.h5.part`` file bit for bit. The callable is called once
    more when the run is complete (phase ``"done"``); what it raises then is a
    :class:`RuntimeWarning`, and the complete run's summary is returned. An existing
    ``output`` is kept unless ``force``; an output another live run holds is refused,
    naming its pid.

    ``specimen`` tests a packing of one's own instead of the scene's generation: a
    :class:`~pygranhet.specimens.Packing`, a run file's snapshot, a LAMMPS dump's
    path (its last frame), a dict or a tuple ``(positions, radii[, box])`` (see
    :func:`pygranhet.specimens.as_given`). The walls are put on its box (``box``
    ``((xmin, ymin), (xmax, ymax))`` replaces it; a snapshot or an array has none, and
    the disks' bounding box is used), the packing is moved so that the box's corner
    is the origin, and it is settled at the generation friction, consolidated and
    sheared as the scene says (specimen kind ``given``: the box size, radius range
    and porosity keys are the packing's). The file keeps the packing as its
    snapshot ``given``. A bad packing raises :class:`~pygranhet.SceneError` naming
    what is wrong (two disks overlapping by a radius, a centre outside the box).

    Returns the summary: path, sidecar, steps, particles, peak q and its strain, the
    final axial and volumetric strains, ``wall_interior_gap`` (the median over the
    shearing past 0.5 % strain of ``(q - q_interior) / q_interior``, SPEC's
    quasi-static check) and ``overlap_mean``, ``overlap_max`` (overlap / d at the start
    of shearing).
    """
    text = None if scene is None else Path(scene).read_text()
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"`every` must be a positive int, got {every!r}")
    if accuracy is not None and not isinstance(accuracy, str):
        raise TypeError(f"`accuracy` must be a str or None, got {accuracy!r}")
    sets = None if overrides is None else _override_strings(overrides)
    if specimen is None and box is not None:
        raise ValueError("`box` is the box of a given `specimen`; pass one with it")
    if specimen is not None:
        from pygranhet.specimens import as_given

        specimen = as_given(specimen, box)
    callback, close = _progress(
        progress, text, seed=seed, rate=rate, accuracy=accuracy, overrides=sets
    )
    try:
        return _native.run_biaxial(
            os.fspath(output),
            scene=text,
            seed=seed,
            rate=rate,
            accuracy=accuracy,
            overrides=sets,
            force=force,
            progress=callback,
            every=every,
            specimen=specimen,
        )
    finally:
        if close is not None:
            close()


def _progress(
    progress: bool | Progress | None, scene: str | None, **resolve: Any
) -> tuple[Progress | None, Callable[[], None] | None]:
    """The callable the engine calls and what closes it afterwards; ``resolve`` (the
    run's accuracy, overrides, seed and rate) reaches the bar's hints."""
    if progress is True:
        try:
            return _tqdm_progress(*_bar_hints(scene, **resolve))
        except ImportError:
            return None, None
    if progress is False or progress is None:
        return None, None
    if callable(progress):
        return progress, None
    raise TypeError(f"`progress` must be a bool or a callable, got {progress!r}")


def resume(
    path: str | os.PathLike[str], *, progress: bool | Progress = True, every: int = 1000
) -> dict[str, Any]:
    """Continue the interrupted run ``path`` (its ``.h5.part``, or the name it will
    have) from its last checkpoint to the end, as ``granhet resume`` does: bit for bit
    the run that was not interrupted. ``progress`` and ``every`` as in
    :func:`biaxial`; returns the same summary.

    Raises
    ------
    pygranhet.FileError
        No interrupted run at ``path``, a file another live run holds, or a damaged
        file (the message says what is wrong).
    """
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"`every` must be a positive int, got {every!r}")
    callback, close = _progress(progress, _run_scene(path) if progress is True else None)
    try:
        return _native.resume_biaxial(os.fspath(path), progress=callback, every=every)
    finally:
        if close is not None:
            close()


def _override_strings(overrides: Mapping[str, Any]) -> list[str]:
    """``{"test.shear_damping": 0.1}`` as the engine's ``KEY=VALUE`` strings, each value
    a TOML literal (a JSON number, string or boolean is one)."""
    if not isinstance(overrides, Mapping):
        raise TypeError(f"`overrides` must be a mapping of scene keys to values, got {overrides!r}")
    out = []
    for key, value in overrides.items():
        if not isinstance(key, str) or not key:
            raise TypeError(f"`overrides` keys must be dotted scene keys (str), got {key!r}")
        if isinstance(value, bool) or isinstance(value, (int, float, str)):
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"`overrides[{key!r}]` must be finite, got {value!r}")
            out.append(f"{key}={json.dumps(value)}")
        else:
            raise TypeError(
                f"`overrides[{key!r}]` must be a number, str or bool, got {type(value).__name__}"
            )
    return out
