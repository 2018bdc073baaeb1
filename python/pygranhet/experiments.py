"""The experiments of the ``granhet`` command, run from Python."""

from __future__ import annotations

import os
from collections.abc import Callable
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
    force: bool = False,
    progress: bool | Progress = True,
    every: int = 1000,
) -> dict[str, Any]:
    """Run the biaxial test into the HDF5 file ``output``: the paper's preset, or
    the TOML ``scene`` file, with optional ``seed`` and axial strain ``rate`` (1/s).
    ``accuracy`` (``"fast"``, ``"default"`` or ``"accurate"``, see
    docs/speed-accuracy.md) replaces the scene's preset; keys the scene gives
    explicitly still win.

    The GIL is released while the engine runs. ``progress`` is True (a tqdm bar,
    when tqdm is installed), False, or a callable ``f(step, phase, axial_strain, q)``
    called every ``every`` steps. Ctrl-C, or an exception from the callable, stops the
    run after a checkpoint and is re-raised; ``granhet resume`` continues the
    ``.h5.part`` file bit for bit. An existing ``output`` is kept unless ``force``.

    Returns the summary: path, sidecar, steps, particles, peak q and its strain, the
    final axial and volumetric strains.
    """
    text = None if scene is None else Path(scene).read_text()
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"`every` must be a positive int, got {every!r}")
    if accuracy is not None and not isinstance(accuracy, str):
        raise TypeError(f"`accuracy` must be a str or None, got {accuracy!r}")
    close: Callable[[], None] | None = None
    callback: Progress | None
    if progress is True:
        try:
            callback, close = _tqdm_progress(_final_strain(text))
        except ImportError:
            callback = None
    elif progress is False or progress is None:
        callback = None
    elif callable(progress):
        callback = progress
    else:
        raise TypeError(f"`progress` must be a bool or a callable, got {progress!r}")
    try:
        return _native.run_biaxial(
            os.fspath(output),
            scene=text,
            seed=seed,
            rate=rate,
            accuracy=accuracy,
            force=force,
            progress=callback,
            every=every,
        )
    finally:
        if close is not None:
            close()
