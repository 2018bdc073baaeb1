"""Every figure of the package, drawn with Agg on small data and checked for what it
says it draws: typeset labels, one colour scale across the panels of a strain map,
a two-colour band mask, force chains in distinct colours with a force scale, h_r and
h_t histograms on common bins, the regression's equation and its line within the
data, the single-run q and eps_v figure, and a progress bar that covers the whole run
and ends at 100 %."""

import inspect
import io
import re

import numpy as np
import pytest

mpl = pytest.importorskip("matplotlib")
mpl.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.cm import ScalarMappable  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.colors import Normalize, to_rgba  # noqa: E402
from matplotlib.text import Annotation  # noqa: E402

import pygranhet  # noqa: E402
from pygranhet import analysis, experiments, paper  # noqa: E402
from pygranhet.analysis import (  # noqa: E402
    LABELS,
    BandTrack,
    CoupleStressSize,
    Fabric,
    FirstPeak,
    ForceChains,
    Heterogeneity,
    ParticleStrain,
    PeakRegression,
    ReplicateSpread,
    ShearBand,
    chain_colors,
    histogram_bins,
    plot_histograms,
)
from pygranhet.files import RunFile  # noqa: E402

#: A specimen of about 170 disks sheared to 3 %, snapshots every 1 %: seconds a run.
SCENE = """seed = {seed}
[specimen]
width = 0.1
height = 0.15
[test]
final_strain = 0.03
[output]
snapshot_strains = [0.0, 0.01, 0.02, 0.03]
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Four small specimens (seeds 1-4), the paper's figures need four."""
    d = tmp_path_factory.mktemp("figures")
    out = []
    for seed in (1, 2, 3, 4):
        scene = d / f"s{seed}.toml"
        scene.write_text(SCENE.format(seed=seed))
        pygranhet.biaxial(d / f"s{seed}.h5", scene=scene, progress=False)
        out.append(pygranhet.open(d / f"s{seed}.h5"))
    return out


@pytest.fixture(scope="module")
def hets(runs):
    found = []
    for run in runs:
        ref = run.shear_snapshots()[0]
        found.append(Heterogeneity().compute(ref.positions, ref.radii, run.box(ref)))
    return found


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def render(fig):
    """Draw the figure to PNG (mathtext is parsed here: a bad label raises)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=50)
    assert buf.getvalue()[:4] == b"\x89PNG"
    return fig


def test_every_label_is_typeset_and_renders():
    fig = plt.figure()
    for k, text in enumerate(LABELS.values()):
        assert text.count("$") >= 2 and text.count("$") % 2 == 0, text
        fig.text(0.05, k / len(LABELS), text)
    render(fig)
    # A malformed label would fail, so the check above can.
    bad = plt.figure()
    bad.text(0.1, 0.1, r"$\varepsilon_{a$")
    with pytest.raises(ValueError):
        render(bad)


def test_heterogeneity_map_and_histogram_on_common_bins(hets):
    het = hets[0]
    n = het.h_r.size
    ax = het.plot(field="h_t")
    fig = render(ax.figure)
    assert isinstance(ax.collections[0], PatchCollection)
    assert len(ax.collections[0].get_paths()) == n
    assert ax.get_xlabel() == LABELS["x"] and ax.get_ylabel() == LABELS["y"]
    assert len(fig.axes) == 2 and fig.axes[1].get_ylabel() == LABELS["h_t"]
    # A fixed scale without a colorbar, to share between panels.
    ax = het.plot(field="h_r", vmin=0.0, vmax=2.0, colorbar=False)
    assert len(ax.figure.axes) == 1
    assert (ax.collections[0].norm.vmin, ax.collections[0].norm.vmax) == (0.0, 2.0)
    with pytest.raises(ValueError, match="not both"):
        het.plot(norm=Normalize(0, 1), vmin=0.0)

    ax = het.plot_histogram(bins=12)
    render(ax.figure)
    bars = ax.patches
    assert len(bars) == 24
    left_r = [b.get_x() for b in bars[:12]]
    left_t = [b.get_x() for b in bars[12:]]
    assert left_r == left_t, "h_r and h_t must share the bin edges"
    edges = histogram_bins([het], 12)
    np.testing.assert_allclose(left_r, edges[:-1])
    assert bars[11].get_x() + bars[11].get_width() == pytest.approx(edges[-1])
    # The bars count what they say.
    counts, _ = np.histogram(het.h_t[het.included], bins=edges)
    np.testing.assert_array_equal([b.get_height() for b in bars[12:]], counts)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0].startswith("$h_r$") and labels[1].startswith("$h_t$")
    assert ax.get_xlabel() == LABELS["h"]


def test_histograms_of_several_specimens_share_one_set_of_bins(hets):
    axes = plot_histograms(hets, names="ABCD", bins=15)
    render(axes[0].figure)
    assert tuple(axes[0].figure.get_size_inches()) == (9.0, 3.5)
    edges = histogram_bins(hets, 15)
    # Every specimen's h_r and h_t must contribute to the common range.
    for h in hets:
        for v in (h.h_r[h.included], h.h_t[h.included]):
            assert edges[0] <= np.nanmin(v) and np.nanmax(v) <= edges[-1]
    for ax, field in zip(axes, ("h_r", "h_t"), strict=True):
        assert ax.get_xlabel() == LABELS[field]
        assert len(ax.patches) == 4
        for patch, h in zip(ax.patches, hets, strict=True):
            xy = patch.get_xy()
            np.testing.assert_allclose(np.unique(xy[:, 0]), edges)
            counts, _ = np.histogram(getattr(h, field)[h.included], bins=edges)
            assert xy[:, 1].max() == counts.max()
        names = [t.get_text().split()[0] for t in ax.get_legend().get_texts()]
        assert names == list("ABCD")
    with pytest.raises(ValueError, match="`names`"):
        plot_histograms(hets, names="AB")


def test_strain_maps_take_a_shared_scale(runs):
    run = runs[0]
    ref, *later = run.shear_snapshots()
    strains = [ParticleStrain().compute(ref.positions, s.positions) for s in later]
    top = float(np.nanpercentile(np.concatenate([s.max_shear for s in strains]), 90))
    norm = Normalize(0.0, top)
    fig, axes = plt.subplots(1, len(later), figsize=(9, 3))
    for ax, snap, st in zip(axes, later, strains, strict=True):
        st.plot(snap.radii, ax=ax, norm=norm, colorbar=False)
    fig.colorbar(ScalarMappable(norm=norm, cmap="magma"), ax=list(axes))
    render(fig)
    assert len(fig.axes) == len(later) + 1
    for ax, st in zip(axes, strains, strict=True):
        coll = ax.collections[0]
        assert (coll.norm.vmin, coll.norm.vmax) == (0.0, top)
        # The scale is applied: a particle at or above vmax has the colormap's top.
        k = int(np.nanargmax(st.max_shear))
        np.testing.assert_allclose(coll.get_facecolors()[k], plt.get_cmap("magma")(1.0))
    # vmin/vmax, and the dots drawn without radii, take the same scale.
    ax = strains[-1].plot(vmin=0.0, vmax=top, field="max_shear")
    render(ax.figure)
    assert (ax.collections[0].norm.vmin, ax.collections[0].norm.vmax) == (0.0, top)
    assert ax.figure.axes[1].get_ylabel() == LABELS["max_shear"]
    ax = strains[-1].plot(0.005, field="volumetric")
    assert ax.figure.axes[1].get_ylabel() == LABELS["volumetric"]


def _synthetic_band():
    rng = np.random.default_rng(8)
    pos = rng.uniform(0.0, 1.0, (4000, 2))
    t = np.radians(60.0)
    dist = np.abs((pos[:, 0] - 0.5) * np.sin(t) - (pos[:, 1] - 0.5) * np.cos(t))
    shear = 0.01 * rng.uniform(0.9, 1.1, 4000) + np.where(dist < 0.03, 0.1, 0.0)
    return ShearBand().compute(pos, 0.008, shear)


def test_the_band_mask_has_exactly_two_colours_and_no_colorbar():
    band = _synthetic_band()
    ax = band.plot()
    fig = render(ax.figure)
    assert len(fig.axes) == 1, "a mask has a legend, not a colorbar"
    coll = ax.collections[0]
    faces = coll.get_facecolors()
    assert len(faces) == band.mask.size
    colours = np.unique(faces, axis=0)
    assert len(colours) == 2
    inside = np.all(faces == to_rgba("C3"), axis=1)
    np.testing.assert_array_equal(inside, band.mask)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == [
        f"above threshold ({band.n_band})",
        f"below ({band.mask.size - band.n_band})",
    ]
    # The band found is marked over the mask: its axis and two edges.
    assert band.inclination is not None and len(ax.lines) == 3
    assert ax.get_xlabel() == LABELS["x"]
    # The band's axis and edges over a map.
    n = len(ax.lines)
    band.mark(ax)
    assert len(ax.lines) == n + 3


def test_force_chains_have_distinct_colours_and_a_force_scale(runs):
    run = runs[0]
    snap = run.shear_snapshots()[-1]
    fc = ForceChains().compute(snap.positions, snap.radii, run.contacts(snap))
    assert len(fc.chains) >= 3
    ax = fc.plot(max_width=3.0)
    render(ax.figure)
    (lc,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    f = fc.forces
    assert len(lc.get_segments()) == f.size
    np.testing.assert_allclose(np.sort(lc.get_linewidths()), np.sort(3.0 * f / f.max()))
    # One dotted line per chain, each chain its own colour, and its contacts in it.
    assert len(ax.lines) == len(fc.chains)
    line_colours = {to_rgba(line.get_color()) for line in ax.lines}
    assert len(line_colours) == len(fc.chains)
    contact_colours = {tuple(c) for c in lc.get_colors()} - {(0.55, 0.55, 0.55, 1.0)}
    assert contact_colours == line_colours
    # The legend's widths are the widths of the forces it names.
    units = {"N": 1.0, "kN": 1e3, "MN": 1e6}
    handles = ax.get_legend().legend_handles
    assert len(handles) == 3
    for h in handles:
        value, unit = h.get_label().split()
        assert h.get_linewidth() == pytest.approx(3.0 * float(value) * units[unit] / f.max())
        assert float(value) * units[unit] <= f.max()
    assert ax.get_legend().get_title().get_text() == f"contact force ({len(fc.chains)} chains)"
    # A common scale for panels that compare.
    ax = fc.plot(max_width=3.0, force_scale=2 * f.max())
    (lc,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert max(lc.get_linewidths()) == pytest.approx(1.5)
    for n in (3, 15, 80):
        assert len(np.unique(chain_colors(n), axis=0)) == n


def test_regression_reads_q_equals_a_minus_b_h_with_its_line_in_the_data():
    h = np.array([0.2, 0.25, 0.3, 0.35])
    q = 312e3 - 540e3 * h + np.array([2e3, -1e3, -2e3, 1e3])
    r = PeakRegression().compute(h, q)
    ax = r.plot(label=f"mean {LABELS['h_r']}", symbol="h_r", names=list("ABCD"))
    fig = render(ax.figure)
    points, line = ax.lines
    assert line.get_xdata().min() >= h.min() and line.get_xdata().max() <= h.max()
    np.testing.assert_allclose(line.get_xdata(), [h.min(), h.max()])
    m = re.fullmatch(
        r"\$q = (-?[\d.]+) ([+-]) ([\d.]+)\\,h_r\$ kPa \(\$R\^2 = ([\d.]+)\$\)", line.get_label()
    )
    assert m, line.get_label()
    assert float(m[1]) == round(r.intercept / 1e3)
    assert m[2] == "-" and float(m[3]) == round(-r.slope / 1e3)
    assert float(m[4]) == pytest.approx(r.r_squared, abs=5e-4)
    assert ax.get_xlabel() == "mean $h_r$" and ax.get_ylabel() == LABELS["first_peak_q"]
    # The names are set off their markers, up and to the right.
    notes = [t for t in ax.texts if isinstance(t, Annotation)]
    assert [t.get_text() for t in notes] == list("ABCD")
    renderer = fig.canvas.get_renderer()
    for note, x, y in zip(notes, h, q / 1e3, strict=True):
        assert note.anncoords == "offset points" and note.xyann == (5, 5)
        px, py = ax.transData.transform((x, y))
        box = note.get_window_extent(renderer)
        assert box.x0 > px and box.y0 > py
    # A positive slope reads with a plus.
    up = PeakRegression().compute(h, 100e3 + 50e3 * h)
    assert up.equation("h_t") == r"$q = 100 + 50.0\,h_t$ kPa"
    with pytest.raises(ValueError, match="`names`"):
        r.plot(names=["A"])


def test_first_peak_spread_couple_stress_fabric_and_band_track(runs):
    run = runs[0]
    rows = run.shear_rows()
    e, q = rows["axial_strain"], rows["q"]
    ax = FirstPeak().compute(e, q, volumetric=rows["volumetric_strain"]).plot()
    render(ax.figure)
    assert ax.get_xlabel() == LABELS["axial_strain"] and ax.get_ylabel() == LABELS["q"]
    np.testing.assert_allclose(ax.lines[0].get_xdata(), 100 * e)

    curves = [(r.shear_rows()["axial_strain"], r.shear_rows()["q"]) for r in runs[:2]]
    curves = [(x[1:], y[1:]) for x, y in curves]  # strictly increasing strain
    ax = ReplicateSpread().compute(curves).plot()
    render(ax.figure)
    assert ax.get_ylabel() == LABELS["spread"] and len(ax.lines) == 3

    ref = run.shear_snapshots()[0]
    cs = CoupleStressSize(n_radii=8, n_centres=10).compute(
        ref.positions, ref.radii, run.contacts(ref), run.box(ref)
    )
    ax = cs.plot()
    render(ax.figure)
    assert [ln.get_label() for ln in ax.lines[:2]] == [LABELS["J(mu_R)"], LABELS["<J>(R)"]]
    assert ax.get_xlabel() == LABELS["R/d"] and ax.get_ylabel() == LABELS["J"]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), cs.j_of_mean)

    fab = Fabric().compute(ref.positions, run.contacts(ref))
    ax = fab.plot(bins=24)
    render(ax.figure)
    assert ax.name == "polar" and len(ax.patches) == 24
    assert ax.lines[0].get_label() == rf"$E(\theta)$, $a = {fab.anisotropy:.3f}$"

    track = BandTrack().compute(run)
    for field in ("inclination", "thickness"):
        ax = track.plot(field=field, label="s1")
        render(ax.figure)
        assert ax.get_ylabel() == LABELS[field]
        assert ax.get_xlabel() == LABELS["axial_strain"]
        np.testing.assert_allclose(ax.lines[0].get_xdata(), 100 * track.axial_strain)


def test_run_file_plot_is_q_and_eps_v_against_eps_a(runs):
    run = runs[1]
    rows = run.shear_rows()
    axes = run.plot()
    fig = render(axes[0].figure)
    assert tuple(fig.get_size_inches()) == (6.0, 6.0) and len(fig.axes) == 2
    ax_q, ax_v = axes
    assert ax_q.get_shared_x_axes().joined(ax_q, ax_v)
    np.testing.assert_allclose(ax_q.lines[0].get_xdata(), 100 * rows["axial_strain"])
    np.testing.assert_allclose(ax_q.lines[0].get_ydata(), rows["q"] / 1e3)
    # Compression positive, as the series is: no sign flip.
    np.testing.assert_allclose(ax_v.lines[0].get_ydata(), 100 * rows["volumetric_strain"])
    assert ax_q.get_ylabel() == LABELS["q"] and ax_v.get_xlabel() == LABELS["axial_strain"]
    assert ax_v.get_ylabel().startswith(LABELS["volumetric_strain"])
    peak = FirstPeak().compute(
        rows["axial_strain"], rows["q"], volumetric=rows["volumetric_strain"]
    )
    marks = {ln.get_marker(): ln for ln in ax_q.lines[1:]}
    glob = marks["s"]
    assert glob.get_xdata()[0] == pytest.approx(100 * peak.global_strain)
    assert glob.get_ydata()[0] == pytest.approx(peak.global_stress / 1e3)
    assert ("o" in marks) == (peak.first is not None)
    # Without the peaks: the two curves (and the zero line of eps_v) only.
    ax_q, ax_v = run.plot(peak=False)
    assert len(ax_q.lines) == 1 and len(ax_v.lines) == 2
    with pytest.raises(TypeError, match="`peak`"):
        run.plot(peak="yes")


def test_the_paper_figures(runs, hets, tmp_path, monkeypatch):
    specimens = [paper._Specimen(name, run) for name, run in zip("ABCD", runs, strict=True)]
    figs = {}
    monkeypatch.setattr(paper.figures, "_save", lambda fig, out, name: figs.__setitem__(name, fig))
    # Sheared to 3 % only, q still rises: no first peak, no fit, the points are drawn.
    assert all(s.first is None for s in specimens)
    paper._draw(tmp_path, specimens, {"h_r": None, "h_t": None})
    for ax in figs["peak_regression.png"].axes:
        assert ax.get_title() == "fewer than three first peaks: no fit"
        assert len(ax.lines) == 1 and len(ax.lines[0].get_xdata()) == 0
    # With the global peaks standing in for the first peaks, the lines are fitted.
    for s in specimens:
        s.first = s.peak.global_peak
    regressions = {f: paper._regression(specimens, f)[0] for f in ("h_r", "h_t")}
    figs.clear()
    paper._draw(tmp_path, specimens, regressions)
    assert set(figs) == set(paper.FIGURES)
    for name, fig in figs.items():
        assert tuple(fig.get_size_inches()) == paper.FIGURES[name], name
        render(fig)
    edges = histogram_bins([s.het for s in specimens])

    # Specimen A's histograms on the bins common to all specimens.
    ax = figs["heterogeneity_A.png"].axes[0]
    n = len(edges) - 1
    assert len(ax.patches) == 2 * n
    lefts = [p.get_x() for p in ax.patches]
    np.testing.assert_allclose(lefts[:n], edges[:-1])
    assert lefts[:n] == lefts[n:]
    # Every specimen, h_r and h_t, on the same edges.
    fig = figs["heterogeneity_histograms.png"]
    steps = [p for ax in fig.axes for p in ax.patches]
    assert len(steps) == 8
    for p in steps:
        np.testing.assert_allclose(np.unique(p.get_xy()[:, 0]), edges)

    # One colour scale and one colorbar for the strain maps.
    fig = figs["strain_maps_A.png"]
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    maps = [ax for ax in fig.axes if ax not in bars]
    assert len(maps) == len(runs[0].shear_snapshots()) - 1 and len(bars) == 1
    scales = {(ax.collections[0].norm.vmin, ax.collections[0].norm.vmax) for ax in maps}
    assert len(scales) == 1
    (vmin, vmax) = scales.pop()
    assert vmin == 0.0 and vmax > 0
    assert bars[0].get_ylabel() == LABELS["max_shear"]
    for ax in maps:
        assert re.fullmatch(r"\$\\varepsilon_a = [\d.]+\$ %", ax.get_title()), ax.get_title()

    # The two force-chain panels on one force scale: the same legend.
    fig = figs["force_chains_A.png"]
    legends = [
        [(h.get_label(), h.get_linewidth()) for h in ax.get_legend().legend_handles]
        for ax in fig.axes
    ]
    assert legends[0] == legends[1]
    widest = [max(c.get_linewidths()) for ax in fig.axes for c in ax.collections]
    assert max(widest) == pytest.approx(2.0) and min(widest) < 2.0 + 1e-12

    # The regressions: the line within the data, the equation, the names off the points.
    fig = figs["peak_regression.png"]
    for ax, field in zip(fig.axes, ("h_r", "h_t"), strict=True):
        reg = regressions[field]
        assert reg is not None
        points, line = ax.lines
        x = points.get_xdata()
        assert x.min() <= line.get_xdata().min() and line.get_xdata().max() <= x.max()
        assert line.get_label().startswith(reg.equation(field))
        assert ax.get_xlabel() == f"mean {LABELS[field]}"
        notes = [t for t in ax.texts if isinstance(t, Annotation)]
        assert [t.get_text() for t in notes] == [s.name for s in specimens]
        assert all(t.xyann == (5, 5) for t in notes)

    for name in ("stress_strain.png", "band_tracking.png"):
        for ax in figs[name].axes:
            assert ax.get_xlabel() == LABELS["axial_strain"], name
    assert figs["stress_strain.png"].axes[0].get_ylabel() == LABELS["q"]
    assert [ax.get_ylabel() for ax in figs["band_tracking.png"].axes] == [
        LABELS["inclination"],
        LABELS["thickness"],
    ]
    assert [ax.get_ylabel() for ax in figs["couple_stress_size.png"].axes] == [LABELS["J"]] * 4


class _Recorder:
    """Replaces tqdm: records where the bar stands at each refresh and its phase."""

    bars: list = []

    def __init__(self, total, **kwargs):
        self.total, self.n, self.history, self.postfix = total, 0.0, [], ""
        self.closed = False
        _Recorder.bars.append(self)

    def set_postfix_str(self, s, refresh=True):
        self.postfix = s

    def refresh(self):
        self.history.append((self.n, self.postfix))

    def close(self):
        self.closed = True


def test_the_progress_bar_covers_generation_and_ends_at_100(tmp_path, monkeypatch):
    import tqdm.auto

    monkeypatch.setattr(tqdm.auto, "tqdm", _Recorder)
    _Recorder.bars = []
    scene = tmp_path / "scene.toml"
    scene.write_text(
        "seed = 5\n[specimen]\nwidth = 0.1\nheight = 0.15\n[test]\nfinal_strain = 0.01\n"
    )
    pygranhet.biaxial(tmp_path / "run.h5", scene=scene, progress=True, every=500)
    (bar,) = _Recorder.bars
    assert bar.closed and bar.total == 100.0
    assert bar.n == 100.0 and bar.history[-1] == (100.0, bar.history[-1][1])
    assert bar.history[-1][1].startswith("done")
    ns = [n for n, _ in bar.history]
    assert all(b >= a for a, b in zip(ns, ns[1:], strict=False)), "the bar never goes back"
    by_phase = {}
    for n, postfix in bar.history:
        phase = "shear" if postfix.startswith("strain") else postfix.split(",")[0]
        by_phase.setdefault(phase, []).append(n)
    assert {"settle", "consolidate", "shear", "done"} <= set(by_phase)
    lo, hi = experiments.BAR_SHARES["generation"]
    for phase in ("expand", "settle"):
        assert all(lo <= n <= hi for n in by_phase.get(phase, [])), phase
    assert max(by_phase["settle"]) > min(by_phase["settle"]), "generation advances the bar"
    assert all(20.0 <= n <= 30.0 for n in by_phase["consolidate"])
    assert all(30.0 <= n <= 100.0 for n in by_phase["shear"])
    assert max(by_phase["shear"]) > 90.0


def test_the_bar_position_of_a_resumed_run_and_its_shares():
    started = {}
    # A resumed run's first report may be in the consolidation: the bar starts there.
    p = experiments._bar_position(0.0, started, 50_000, "consolidate", float("nan"), 0.1, 1000)
    assert p == 20.0
    p2 = experiments._bar_position(p, started, 60_000, "consolidate", float("nan"), 0.1, 1000)
    assert p2 == pytest.approx(20.0 + 10.0 * 10_000 / 20_000)
    assert experiments._bar_position(p2, started, 61_000, "shear", 0.05, 0.1, 1000) == 65.0
    # Never backward, whatever is reported; 100 at the end.
    assert experiments._bar_position(65.0, started, 62_000, "expand", 0.0, 0.1, 1000) == 65.0
    assert experiments._bar_position(65.0, started, 62_000, "shear", 0.2, 0.1, 1000) == 100.0
    assert experiments._bar_position(40.0, started, 70_000, "done", 0.1, 0.1, 1000) == 100.0
    assert experiments._bar_position(0.0, {}, 500, "expand", 0.0, 0.1, 1000) == 5.0
    assert experiments._bar_hints(SCENE.format(seed=1)) == (0.03, 5 * 200)
    # The run's overrides reach the bar: its final strain is the run's.
    sets = ["test.final_strain=0.002", "specimen.stage_steps=100"]
    assert experiments._bar_hints(None, overrides=sets) == (0.002, 5 * 100)


#: Every plot method and figure function of the package, and the test that draws it.
COVERED = {
    "analysis.Heterogeneity.plot": "test_heterogeneity_map_and_histogram_on_common_bins",
    "analysis.Heterogeneity.plot_histogram": "test_heterogeneity_map_and_histogram_on_common_bins",
    "analysis.plot_histograms": "test_histograms_of_several_specimens_share_one_set_of_bins",
    "analysis.ParticleStrain.plot": "test_strain_maps_take_a_shared_scale",
    "analysis.FirstPeak.plot": "test_first_peak_spread_couple_stress_fabric_and_band_track",
    "analysis.ReplicateSpread.plot": "test_first_peak_spread_couple_stress_fabric_and_band_track",
    "analysis.PeakRegression.plot": "test_regression_reads_q_equals_a_minus_b_h_with_its_line_in_"
    "the_data",
    "analysis.ForceChains.plot": "test_force_chains_have_distinct_colours_and_a_force_scale",
    "analysis.CoupleStressSize.plot": "test_first_peak_spread_couple_stress_fabric_and_band_track",
    "analysis.Fabric.plot": "test_first_peak_spread_couple_stress_fabric_and_band_track",
    "analysis.ShearBand.plot": "test_the_band_mask_has_exactly_two_colours_and_no_colorbar",
    "analysis.ShearBand.mark": "test_the_band_mask_has_exactly_two_colours_and_no_colorbar",
    "analysis.BandTrack.plot": "test_first_peak_spread_couple_stress_fabric_and_band_track",
    "files.RunFile.plot": "test_run_file_plot_is_q_and_eps_v_against_eps_a",
    "paper._draw": "test_the_paper_figures",
}


def test_every_plot_method_of_the_package_is_drawn_here():
    found = {f"analysis.{name}" for name, _ in inspect.getmembers(analysis, inspect.isfunction)
             if name.startswith("plot")}  # fmt: skip
    for cls_name, cls in inspect.getmembers(analysis, inspect.isclass):
        if not cls.__module__.startswith(analysis.__name__ + "."):
            continue
        for name, _ in inspect.getmembers(cls, inspect.isfunction):
            if name.startswith("plot") or name == "mark":
                found.add(f"analysis.{cls_name}.{name}")
    found |= {f"files.RunFile.{n}" for n in dir(RunFile) if n.startswith("plot")}
    found.add("paper._draw")
    assert found == set(COVERED)
    tests = {name for name, value in globals().items() if inspect.isfunction(value)}
    assert set(COVERED.values()) <= tests


#: How the gallery's code calls each plot method (its objects' names there).
GALLERY_CALLS = {
    "analysis.Heterogeneity.plot": "het.plot(",
    "analysis.Heterogeneity.plot_histogram": "het.plot_histogram(",
    "analysis.plot_histograms": "plot_histograms(",
    "analysis.ParticleStrain.plot": "strain.plot(",
    "analysis.FirstPeak.plot": "peak.plot(",
    "analysis.ReplicateSpread.plot": "spread.plot(",
    "analysis.PeakRegression.plot": "reg.plot(",
    "analysis.ForceChains.plot": "chains.plot(",
    "analysis.CoupleStressSize.plot": "cs.plot(",
    "analysis.Fabric.plot": "fabric.plot(",
    "analysis.ShearBand.plot": "band.plot(",
    "analysis.ShearBand.mark": ".mark(",
    "analysis.BandTrack.plot": "track.plot(",
    "files.RunFile.plot": "run.plot(",
}


def test_the_gallery_shows_every_plot_method():
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("gallery", root / "benches" / "gallery.py")
    gallery = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gallery)
    assert set(GALLERY_CALLS) == set(COVERED) - {"paper._draw"}
    code = gallery.SETUP + "".join(block for *_, block in gallery.FIGURES)
    for name, call in GALLERY_CALLS.items():
        assert call in code, name
    page = (root / "docs" / "gallery.md").read_text()
    for file, _, _, block in gallery.FIGURES:
        assert f"(gallery/{file}.png)" in page and block.rstrip() in page, file
        png = root / "docs" / "gallery" / f"{file}.png"
        assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size <= gallery.MAX_BYTES
