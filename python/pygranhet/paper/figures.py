"""The paper's figures drawn from the analysed specimens (part of :mod:`pygranhet.paper`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from pygranhet.analysis import (
    LABELS,
    ForceChains,
    ParticleStrain,
    ShearBand,
    histogram_bins,
    plot_histograms,
)
from pygranhet.paper.analyses import _evenly, _Specimen
from pygranhet.paper.scenes import DPI, FIGURES, N_STRAIN_MAPS


def _figure(name: str) -> Any:
    from matplotlib.figure import Figure

    w, h = FIGURES[name]
    return Figure(figsize=(w, h), dpi=DPI, layout="constrained")


def _save(fig: Any, out: Path, name: str) -> None:
    fig.savefig(out / name, dpi=DPI)


def _strain_title(strain: float) -> str:
    return rf"$\varepsilon_a = {100 * strain:.1f}$ %"


def _draw(out: Path, specimens: list[_Specimen], regressions: dict[str, Any]) -> None:
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    a = specimens[0]
    # Bins common to every histogram of every specimen: h_r against h_t, and one
    # specimen against another, compare bin by bin.
    edges = histogram_bins([s.het for s in specimens])
    # Heterogeneity distributions of specimen A: histograms, then the two maps.
    fig = _figure("heterogeneity_A.png")
    axes = fig.subplots(1, 3)
    a.het.plot_histogram(ax=axes[0], bins=edges)
    axes[0].set_title("specimen A, reference state")
    a.het.plot(ax=axes[1], field="h_r")
    a.het.plot(ax=axes[2], field="h_t")
    _save(fig, out, "heterogeneity_A.png")

    # The h_r and h_t histograms of every specimen on the same bins.
    fig = _figure("heterogeneity_histograms.png")
    axes = fig.subplots(1, 2, sharey=True)
    plot_histograms([s.het for s in specimens], [s.name for s in specimens], axes, edges)
    for ax in axes:
        ax.set_title("reference state, included particles")
    _save(fig, out, "heterogeneity_histograms.png")

    # Strain maps of specimen A with the band marked, on one colour scale: from 0 to
    # the 99th percentile of the maximum shear over all the panels (larger values
    # saturate, the colorbar's arrow says so).
    shear = a.run.shear_snapshots()[1:]
    chosen = _evenly(shear, N_STRAIN_MAPS)
    strains = [ParticleStrain().compute(a.reference.positions, s.positions) for s in chosen]
    pooled = np.concatenate([st.max_shear for st in strains])
    top = float(np.nanpercentile(pooled, 99)) if np.isfinite(pooled).any() else 1.0
    norm = Normalize(vmin=0.0, vmax=top if top > 0 else 1.0)
    fig = _figure("strain_maps_A.png")
    axes = np.atleast_1d(fig.subplots(1, len(chosen), sharey=True))
    for ax, snap, strain in zip(axes, chosen, strains, strict=True):
        strain.plot(snap.radii, ax=ax, field="max_shear", norm=norm, colorbar=False)
        band = ShearBand().compute(snap.positions, snap.radii, strain.max_shear)
        band.mark(ax)
        ax.set_title(_strain_title(snap.axial_strain - a.reference.axial_strain))
    for ax in axes[1:]:
        ax.set_ylabel("")
    fig.colorbar(
        ScalarMappable(norm=norm, cmap="magma"),
        ax=list(axes),
        label=LABELS["max_shear"],
        extend="max",
        shrink=0.9,
    )
    _save(fig, out, "strain_maps_A.png")

    # Force chains of specimen A: at the reference and near the first peak, widths
    # on one force scale (the larger of the two snapshots' largest forces).
    target = a.first["strain"] if a.first is not None else a.peak.global_strain
    near = min(shear, key=lambda s: abs(s.axial_strain - target))
    found = [
        ForceChains().compute(snap.positions, snap.radii, a.run.contacts(snap))
        for snap in (a.reference, near)
    ]
    scale = max((float(np.max(c.forces)) for c in found if c.forces.size), default=1.0)
    fig = _figure("force_chains_A.png")
    axes = fig.subplots(1, 2)
    for ax, snap, chains in zip(axes, (a.reference, near), found, strict=True):
        chains.plot(ax=ax, max_width=2.0, force_scale=scale)
        ax.set_title(
            f"{_strain_title(snap.axial_strain)}: {len(chains.chains)} chains, "
            f"{100 * chains.fraction_in_chains:.0f} % of particles"
        )
    _save(fig, out, "force_chains_A.png")

    # Stress–strain and volumetric curves with the first peaks.
    fig = _figure("stress_strain.png")
    ax_q, ax_v = fig.subplots(1, 2)
    for k, s in enumerate(specimens):
        color = f"C{k}"
        s.peak.plot(ax=ax_q, color=color, label=s.name)
        e, ev = s.rows["axial_strain"], s.rows["volumetric_strain"]
        ax_v.plot(100 * e, 100 * ev, color=color, lw=1, label=s.name)
        if s.first is not None:
            # The peak's index is on the detector's strain grid: place it by strain.
            ef = s.first["strain"]
            ax_v.plot(100 * ef, 100 * np.interp(ef, e, ev), "o", color=color)
    ax_q.legend(fontsize="small", ncols=2)
    ax_v.axhline(0.0, color="0.6", lw=0.8, zorder=0)
    ax_v.set_xlabel(LABELS["axial_strain"])
    ax_v.set_ylabel(LABELS["volumetric_strain"] + ", compression $+$")
    ax_v.legend(fontsize="small")
    _save(fig, out, "stress_strain.png")

    # Band inclination and thickness against axial strain.
    fig = _figure("band_tracking.png")
    ax_i, ax_t = fig.subplots(1, 2)
    for k, s in enumerate(specimens):
        s.track.plot(ax=ax_i, field="inclination", color=f"C{k}", label=s.name)
        s.track.plot(ax=ax_t, field="thickness", color=f"C{k}", label=s.name)
    _save(fig, out, "band_tracking.png")

    # First peak against mean heterogeneity, with the fitted lines over the data.
    fig = _figure("peak_regression.png")
    for ax, field in zip(fig.subplots(1, 2), ("h_r", "h_t"), strict=True):
        reg = regressions[field]
        have = [s for s in specimens if s.first is not None]
        names = [s.name for s in have]
        label = f"mean {LABELS[field]}"
        if reg is not None:
            reg.plot(ax=ax, label=label, symbol=field, names=names)
        else:
            x = [getattr(s.het, f"mean_{field}") for s in have]
            y = [s.first["stress"] / 1e3 for s in have if s.first is not None]
            ax.plot(x, y, "o", color="k")
            for xi, yi, name in zip(x, y, names, strict=True):
                ax.annotate(
                    name, (xi, yi), xytext=(5, 5), textcoords="offset points", fontsize="small"
                )
            ax.set_xlabel(label)
            ax.set_ylabel(LABELS["first_peak_q"])
            ax.set_title("fewer than three first peaks: no fit")
    _save(fig, out, "peak_regression.png")

    # Couple-stress size curves, one panel per specimen.
    fig = _figure("couple_stress_size.png")
    for ax, s in zip(np.ravel(fig.subplots(2, 2)), specimens, strict=True):
        s.couple.plot(ax=ax)
        ax.set_title(f"specimen {s.name}, reference state")
    _save(fig, out, "couple_stress_size.png")
