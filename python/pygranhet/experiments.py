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


def _tqdm_progress(final_strain_hint: float = 0.15) -> tuple[Progress, Callable[[], None]]:
    from tqdm.auto import tqdm

    bar = tqdm(total=100.0, unit="%", bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} % {postfix}")

    def update(step: int, phase: str, strain: float, q: float) -> None:
        if phase == "shear":
            bar.n = min(100.0, 100.0 * strain / final_strain_hint)
            bar.set_postfix_str(f"strain {100 * strain:.2f} %, q {q / 1e3:.1f} kPa", refresh=False)
        else:
            bar.set_postfix_str(f"{phase}, step {step}", refresh=False)
        bar.refresh()

    return update, bar.close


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
    when tqdm is installed), False, or a callable ``f(step, phase, axial_strain, q)``
    called every ``every`` steps. Ctrl-C, or an exception from the callable, stops the
    run after a checkpoint and is re-raised; ``granhet resume`` continues the
    ``.h5.part`` file bit for bit. The callable is called once more when the run is
    complete (phase ``"done"``); what it raises then is a :class:`RuntimeWarning`, and
    the complete run's summary is returned. An existing ``output`` is kept unless
    ``force``; an output another live run holds is refused, naming its pid.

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
    callback, close = _progress(progress, text)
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
        )
    finally:
        if close is not None:
            close()


def _progress(
    progress: bool | Progress | None, scene: str | None
) -> tuple[Progress | None, Callable[[], None] | None]:
    """The callable the engine calls and what closes it afterwards."""
    if progress is True:
        try:
            return _tqdm_progress(_final_strain(scene))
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
    callback, close = _progress(progress, None)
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
