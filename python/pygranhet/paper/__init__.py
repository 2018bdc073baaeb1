"""The paper's figures reproduced (Wang and Chu 2016, see SPEC): specimens A–D run
through the biaxial test, analysed and drawn, with every number behind the figures
in ``summary.json``.

``python -m pygranhet paper --out DIR`` (or ``examples/paper.py``) calls
:func:`main`; :func:`run` is the same from Python. ``--quick`` runs reduced
specimens (the same material, confining stress and seeds on a small box, to a
shorter final strain) so the whole set is made in about a minute.

What is computed, per specimen, on its run file (``DIR/runs/specimen_<x>.h5``):

- heterogeneous degrees at the reference state (the start of shearing), inside the
  walls of that state (:class:`~pygranhet.analysis.Heterogeneity`);
- first and global peaks of ``q`` against axial strain over the shearing
  (:class:`~pygranhet.analysis.FirstPeak`, SPEC defaults);
- the largest relative deviation of the lateral stress from the confining stress
  over the shearing (the servo's error);
- the shear band of every snapshot of the shearing, strain from the reference
  (:class:`~pygranhet.analysis.BandTrack`), its final inclination and thickness;
- couple-stress volume averages at the reference state and the characterization
  size (:class:`~pygranhet.analysis.CoupleStressSize`) [choice: the state before
  any deviatoric loading, common to all four specimens];
- force chains of specimen A at the reference and at the snapshot nearest its first
  peak (:class:`~pygranhet.analysis.ForceChains`);

and across specimens the first peak against mean ``h_r`` and mean ``h_t``
(:class:`~pygranhet.analysis.PeakRegression`).

The package: :mod:`~pygranhet.paper.scenes` (specimens, sizes, outputs),
:mod:`~pygranhet.paper.analyses` (one specimen's analyses, the regressions),
:mod:`~pygranhet.paper.figures`, :mod:`~pygranhet.paper.pipeline` (:func:`run`) and
:mod:`~pygranhet.paper.cli` (:func:`main`).
"""

from __future__ import annotations

# The private helpers the tests and the gallery draw with.
from pygranhet.paper.analyses import _finite as _finite
from pygranhet.paper.analyses import _regression as _regression
from pygranhet.paper.analyses import _Specimen as _Specimen
from pygranhet.paper.cli import main, parser
from pygranhet.paper.figures import _draw as _draw
from pygranhet.paper.pipeline import run
from pygranhet.paper.scenes import (
    DPI,
    FIGURES,
    FIRST_PEAK,
    N_STRAIN_MAPS,
    QUICK,
    SEEDS,
    SPECIMENS,
    SUMMARY,
    outputs,
    scene_text,
)

__all__ = [
    "DPI",
    "FIGURES",
    "FIRST_PEAK",
    "N_STRAIN_MAPS",
    "QUICK",
    "SEEDS",
    "SPECIMENS",
    "SUMMARY",
    "main",
    "outputs",
    "parser",
    "run",
    "scene_text",
]
