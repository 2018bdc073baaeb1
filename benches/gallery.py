"""The figure gallery: runs the small biaxial test of examples/small.toml (361 disks,
about ten seconds), draws every figure of the package from it with the code blocks
below, saves each as docs/gallery/<name>.png (100 dpi) and writes docs/gallery.md
with each image beside the exact code that made it.

    python benches/gallery.py            # from the repository root

The code blocks run in one namespace, in order, in a scratch directory holding a
copy of examples/small.toml; each figure block leaves its figure in ``fig``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
DPI = 100
#: The largest PNG the gallery keeps, bytes.
MAX_BYTES = 150_000

SETUP = """\
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize

import pygranhet
from pygranhet.analysis import (
    LABELS, BandTrack, CoupleStressSize, Fabric, FirstPeak, ForceChains,
    Heterogeneity, ParticleStrain, PeakRegression, ReplicateSpread, ShearBand,
    plot_histograms,
)

pygranhet.biaxial("small.h5", scene="examples/small.toml", progress=False, force=True)
run = pygranhet.open("small.h5")
shear = run.shear_snapshots()      # the reference state (0 %) to the end (15 %)
ref, last = shear[0], shear[-1]
het = Heterogeneity().compute(ref.positions, ref.radii, run.box(ref))
"""

#: (file name, title, what it shows, code).
FIGURES: list[tuple[str, str, str, str]] = [
    (
        "run_plot",
        "One run: q and εv against εa",
        "`RunFile.plot()`: the shearing's deviator stress and volumetric strain "
        "(compression positive, as the time series is) on a shared axial-strain axis, "
        "the first and global peaks marked (`FirstPeak` with its defaults).",
        """\
axes = run.plot()
fig = axes[0].figure
""",
    ),
    (
        "first_peak",
        "The first peak and its markers",
        "`FirstPeak.plot()`: the curve, the first peak with the bar of its threshold, "
        "the global peak and the dilatancy and sliding markers.",
        """\
rows = run.shear_rows()
peak = FirstPeak(min_prominence=5e3).compute(
    rows["axial_strain"], rows["q"],
    volumetric=rows["volumetric_strain"], sliding=rows["sliding_fraction"],
)
fig, ax = plt.subplots(figsize=(6.5, 4), layout="constrained")
peak.plot(ax=ax)
""",
    ),
    (
        "heterogeneity_maps",
        "Heterogeneous degrees h_r and h_t",
        "`Heterogeneity.plot()`: each disk to scale coloured by its degree; the disks "
        "within two diameters of the walls, left out of the means, in grey.",
        """\
fig, axes = plt.subplots(1, 2, figsize=(8, 4.2), layout="constrained")
het.plot(ax=axes[0], field="h_r")
het.plot(ax=axes[1], field="h_t")
""",
    ),
    (
        "heterogeneity_histogram",
        "h_r and h_t histograms on common bins",
        "`Heterogeneity.plot_histogram()`: both degrees on the same bin edges "
        "(`analysis.histogram_bins`).",
        """\
fig, ax = plt.subplots(figsize=(6, 3.8), layout="constrained")
het.plot_histogram(ax=ax, bins=25)
""",
    ),
    (
        "histograms_several",
        "Several states or specimens on one set of bins",
        "`analysis.plot_histograms()`: here the start and the end of the shearing of "
        "the same specimen; the paper's `heterogeneity_histograms.png` draws specimens "
        "A–D so.",
        """\
het_last = Heterogeneity().compute(last.positions, last.radii, run.box(last))
axes = plot_histograms([het, het_last], ["start of shearing", "at 15 %"], bins=25)
fig = axes[0].figure
""",
    ),
    (
        "strain_maps",
        "Strain maps on one colour scale",
        "`ParticleStrain.plot(norm=..., colorbar=False)` on every panel and one colorbar "
        "for all: the maximum shear from the reference state, from 0 to the 99th "
        "percentile over the panels (the arrow: larger values saturate); "
        "`ShearBand.mark` draws each band's axis and edges.",
        """\
chosen = [run.snapshot(strain=e) for e in (0.05, 0.10, 0.15)]
strains = [ParticleStrain().compute(ref.positions, s.positions) for s in chosen]
top = np.nanpercentile(np.concatenate([s.max_shear for s in strains]), 99)
norm = Normalize(vmin=0.0, vmax=top)
fig, axes = plt.subplots(1, 3, figsize=(10, 4), layout="constrained", sharey=True)
for ax, snap, strain in zip(axes, chosen, strains):
    strain.plot(snap.radii, ax=ax, norm=norm, colorbar=False)
    ShearBand().compute(snap.positions, snap.radii, strain.max_shear).mark(ax)
    ax.set_title(rf"$\\varepsilon_a = {100 * (snap.axial_strain - ref.axial_strain):.0f}$ %")
fig.colorbar(ScalarMappable(norm=norm, cmap="magma"), ax=list(axes),
             label=LABELS["max_shear"], extend="max")
""",
    ),
    (
        "shear_band",
        "The shear band as a two-colour mask",
        "`ShearBand.plot()`: the particles in the band and the others, with a two-entry "
        "legend instead of a colorbar.",
        """\
strain = ParticleStrain().compute(ref.positions, last.positions)
band = ShearBand().compute(last.positions, last.radii, strain.max_shear)
fig, ax = plt.subplots(figsize=(4.5, 5), layout="constrained")
band.plot(ax=ax)
""",
    ),
    (
        "band_tracking",
        "The band over the shearing",
        "`BandTrack.plot()`: inclination and thickness of the band of every snapshot.",
        """\
track = BandTrack().compute(run)
fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
track.plot(ax=axes[0], field="inclination")
track.plot(ax=axes[1], field="thickness")
""",
    ),
    (
        "force_chains",
        "Force chains with a force scale",
        "`ForceChains.plot()`: every contact with its width proportional to its force "
        "(the legend gives widths of named forces), grey outside the chains, each chain "
        "in its own colour.",
        """\
snap = run.snapshot(strain=0.05)
chains = ForceChains().compute(snap.positions, snap.radii, run.contacts(snap))
fig, ax = plt.subplots(figsize=(5, 6), layout="constrained")
chains.plot(ax=ax, max_width=2.5)
""",
    ),
    (
        "fabric_rose",
        "Contact fabric",
        "`Fabric.plot()`: the rose of contact normals with the fitted "
        "E(θ) = (1 + a cos 2(θ − θa)) / 2π.",
        """\
fabric = Fabric().compute(last.positions, run.contacts(last))
fig, ax = plt.subplots(figsize=(4.5, 4.5), subplot_kw={"projection": "polar"},
                       layout="constrained")
fabric.plot(ax=ax)
""",
    ),
    (
        "couple_stress_size",
        "Couple stress and the characterization size",
        "`CoupleStressSize.plot()`: J(μ_R) and ⟨J⟩(R) against R/d, the size marked.",
        """\
cs = CoupleStressSize().compute(ref.positions, ref.radii, run.contacts(ref), run.box(ref))
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
cs.plot(ax=ax)
""",
    ),
    (
        "peak_regression",
        "Peak against heterogeneity",
        "`PeakRegression.plot()`: the fitted line over the range of the data, its "
        "equation in the legend, the specimens named beside their markers. The numbers "
        "here are made up for the picture; `python -m pygranhet paper` fits specimens "
        "A–D.",
        """\
h_r = [0.219, 0.231, 0.240, 0.252]
q_peak = [255e3, 246e3, 241e3, 226e3]           # Pa
reg = PeakRegression().compute(h_r, q_peak)
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
reg.plot(ax=ax, label=f"mean {LABELS['h_r']}", symbol="h_r", names="ABCD")
""",
    ),
    (
        "replicate_spread",
        "Spread of replicate curves",
        "`ReplicateSpread.plot()`: the largest less the smallest q of replicates at each "
        "strain; here the run's curve and two copies offset by made-up noise stand in "
        "for replicates (`benches/validation.py` measures real ones).",
        """\
e, q = rows["axial_strain"][1:], rows["q"][1:]
noise = np.random.default_rng(0).normal(0.0, 2e3, (2, e.size))
spread = ReplicateSpread().compute([(e, q), (e, q + noise[0]), (e, q + noise[1])])
fig, ax = plt.subplots(figsize=(6, 3.8), layout="constrained")
spread.plot(ax=ax)
""",
    ),
]


def _palette(path: Path) -> None:
    """Rewrite the PNG with a 256-colour palette (Pillow, matplotlib's own
    dependency): the disk maps' antialiased edges otherwise make them several
    hundred kB."""
    from PIL import Image

    with Image.open(path) as im:
        small = im.convert("RGB").quantize(colors=256)
    small.save(path, optimize=True)


def page(seconds: float) -> str:
    """The text of docs/gallery.md."""
    intro = textwrap.fill(
        f"It runs the small biaxial test of `examples/small.toml` (361 disks) and took "
        f"{seconds:.0f} s. The blocks run in order in one namespace, in a scratch "
        "directory holding a copy of `examples/small.toml`; each PNG is saved with "
        f"`fig.savefig(path, dpi={DPI})` and reduced to a 256-colour palette. "
        "Labels are matplotlib mathtext (`pygranhet.analysis.LABELS`), so no LaTeX "
        "installation is needed.",
        width=88,
    )
    out = [
        "# Figure gallery",
        "",
        "Every figure the package draws, each with the code that made it. Regenerate the",
        "page and its images (docs/gallery/) with one command from the repository root:",
        "",
        "```sh",
        "python benches/gallery.py",
        "```",
        "",
        intro,
        "",
        "## Setup",
        "",
        "```python",
        SETUP.rstrip(),
        "```",
        "",
    ]
    for name, title, what, code in FIGURES:
        out += [
            f"## {title}",
            "",
            textwrap.fill(what, width=88),
            "",
            f"![{title}](gallery/{name}.png)",
            "",
            "```python",
            code.rstrip(),
            "```",
            "",
        ]
    out += [
        "## The paper's figures",
        "",
        textwrap.fill(
            "`python -m pygranhet paper --out DIR --quick` (about a minute) draws the "
            "paper's figures of specimens A–D with the same methods, in `paper._draw`: "
            "their list is in docs/paper.md; "
            "tests/python/test_figures.py checks every one.",
            width=88,
        ),
        "",
    ]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "docs"), help="where gallery.md goes")
    args = p.parse_args(argv)
    import matplotlib.pyplot as plt

    docs = Path(args.out)
    images = docs / "gallery"
    images.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    sizes: dict[str, int] = {}
    here = os.getcwd()
    with tempfile.TemporaryDirectory() as scratch:
        (Path(scratch) / "examples").mkdir()
        shutil.copy(ROOT / "examples" / "small.toml", Path(scratch) / "examples")
        os.chdir(scratch)
        try:
            ns: dict = {}
            exec(compile(SETUP, "<setup>", "exec"), ns)  # noqa: S102 - the page's own code
            for name, _, _, code in FIGURES:
                exec(compile(code, f"<{name}>", "exec"), ns)  # noqa: S102
                fig = ns.pop("fig")
                path = images / f"{name}.png"
                fig.savefig(path, dpi=DPI)
                plt.close("all")
                _palette(path)
                sizes[name] = path.stat().st_size
                print(f"{path.relative_to(docs)}: {sizes[name] / 1e3:.0f} kB", file=sys.stderr)
        finally:
            os.chdir(here)
    seconds = time.perf_counter() - t0
    (docs / "gallery.md").write_text(page(seconds))
    big = {k: v for k, v in sizes.items() if v > MAX_BYTES}
    if big:
        print(f"larger than {MAX_BYTES} bytes: {big}", file=sys.stderr)
        return 1
    print(f"docs/gallery.md and {len(sizes)} images in {seconds:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
