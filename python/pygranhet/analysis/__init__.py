"""Analyses as compute objects, in the manner of freud: parameters in the constructor,
``compute(...)`` returns ``self``, results are properties (reading one before
``compute`` raises), ``plot(ax=None)`` returns the Axes. The computation is in Rust
(``hetero-analysis``), and so are the checks of the parameters: each constructor
hands its parameters to hetero-analysis's ``validate`` and a bad one raises
:class:`pygranhet.AnalysisError` (also a ``ValueError``) naming it, the error the
computation would raise. This module converts once and plots.

One module per analysis, mirroring hetero-analysis's modules: ``heterogeneity``,
``strain``, ``peak``, ``stress``, ``force_chains``, ``couple_stress``, ``packing``,
``fabric``, ``shear_band``, ``consistency``."""

from __future__ import annotations

from pygranhet.analysis._base import DEFAULTS, LABELS, NotComputedError
from pygranhet.analysis.consistency import Consistency
from pygranhet.analysis.couple_stress import CoupleStressSize
from pygranhet.analysis.fabric import Fabric
from pygranhet.analysis.force_chains import ForceChains, chain_colors
from pygranhet.analysis.heterogeneity import Heterogeneity, histogram_bins, plot_histograms
from pygranhet.analysis.packing import PackingStructure
from pygranhet.analysis.peak import FirstPeak, PeakRegression, ReplicatePeakStats, ReplicateSpread
from pygranhet.analysis.shear_band import BandTrack, ShearBand
from pygranhet.analysis.strain import ParticleStrain
from pygranhet.analysis.stress import RegionStress

__all__ = [
    "DEFAULTS",
    "BandTrack",
    "Consistency",
    "CoupleStressSize",
    "Fabric",
    "FirstPeak",
    "ForceChains",
    "Heterogeneity",
    "LABELS",
    "NotComputedError",
    "PackingStructure",
    "ParticleStrain",
    "PeakRegression",
    "RegionStress",
    "ReplicatePeakStats",
    "ReplicateSpread",
    "ShearBand",
    "chain_colors",
    "histogram_bins",
    "plot_histograms",
]
