"""pygranhet.analysis: compute objects over hetero-analysis."""

import numpy as np
import pytest

import pygranhet
from pygranhet.analysis import Heterogeneity, NotComputedError

D = 0.01


def hex_lattice(n=20, angle=0.0):
    pos = np.array(
        [
            [i * D + (D / 2 if j % 2 else 0.0), j * D * np.sqrt(3) / 2]
            for j in range(n)
            for i in range(n)
        ]
    )
    c, s = np.cos(angle), np.sin(angle)
    return pos @ np.array([[c, s], [-s, c]])


def test_hexagonal_lattice_has_zero_degrees_for_any_rotation():
    for angle in (0.0, 0.3, 1.1):
        pos = hex_lattice(angle=angle)
        h = Heterogeneity().compute(pos, D / 2)
        # Without walls nothing is excluded: only shells away from the lattice's free
        # edge are complete. Rust tests hold 1e-12 for the same lattices.
        centre = pos.mean(axis=0)
        inner = np.hypot(*(pos - centre).T) < 6 * D
        assert inner.sum() > 100
        assert np.max(h.h_r[inner]) < 1e-12 and np.max(h.h_t[inner]) < 1e-12
        assert h.n_included == 400
    box = ((-D, -D), (20.5 * D, 17 * D))
    h = Heterogeneity().compute(hex_lattice(), D / 2, box=box)
    assert h.mean_h_r < 1e-12 and h.mean_h_t < 1e-12 and 0 < h.n_included < 400


def test_random_packing_is_heterogeneous_and_walls_exclude_the_margin():
    rng = np.random.default_rng(5)
    pos = hex_lattice() + rng.uniform(-0.2 * D, 0.2 * D, (400, 2))
    box = ((-D, -D), (20 * D, 18 * D))
    h = Heterogeneity().compute(pos, D / 2, box=box)
    assert 0 < h.mean_h_r < 6 and 0 < h.mean_h_t < 6
    assert 0 < h.n_included < 400
    assert h.near_boundary.sum() + h.n_included == 400
    # The mean is over the included particles only.
    assert h.mean_h_r == pytest.approx(np.mean(h.h_r[h.included]), rel=1e-12)


def test_results_before_compute_and_bad_input_are_clear_errors():
    h = Heterogeneity()
    with pytest.raises(NotComputedError, match="compute"):
        _ = h.h_r
    with pytest.raises(ValueError, match="`n_neighbors`"):
        Heterogeneity(n_neighbors=2)
    with pytest.raises(ValueError, match="`positions`"):
        h.compute(np.zeros((5, 3)), 0.005)
    with pytest.raises(ValueError, match="`radii`"):
        h.compute(np.zeros((5, 2)), np.ones(4))
    with pytest.raises(pygranhet.AnalysisError, match="same point"):
        h.compute(np.zeros((10, 2)), 0.005)
    assert "n_neighbors=6" in repr(h)


def test_plots_return_axes_with_one_patch_per_particle():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    rng = np.random.default_rng(1)
    pos = hex_lattice(10) + rng.uniform(-0.1 * D, 0.1 * D, (100, 2))
    h = Heterogeneity().compute(pos, D / 2)
    ax = h.plot(field="h_t")
    assert len(ax.collections[0].get_paths()) == 100
    ax2 = h.plot_histogram()
    assert len(ax2.patches) > 0


def test_particle_strain_recovers_an_affine_map_exactly():
    from pygranhet.analysis import ParticleStrain

    rng = np.random.default_rng(2)
    x0 = rng.uniform(0.0, 1.0, (300, 2))
    f = np.array([[1.02, 0.01], [-0.005, 0.97]])
    x1 = x0 @ f.T + [0.3, -0.1]
    s = ParticleStrain().compute(x0, x1)
    # An affine map is fitted exactly: rounding only (1e-12 of the unit strains).
    np.testing.assert_allclose(s.deformation_gradient, np.broadcast_to(f, (300, 2, 2)), atol=1e-12)
    eps = 0.5 * (f + f.T) - np.eye(2)
    np.testing.assert_allclose(s.small_strain, np.broadcast_to(eps, (300, 2, 2)), atol=1e-12)
    np.testing.assert_allclose(s.volumetric, np.trace(eps), atol=1e-12)
    assert np.max(s.d2min) < 1e-24
    assert not s.degenerate.any()


def test_particle_strain_flags_collinear_neighbourhoods_and_checks_shapes():
    from pygranhet.analysis import ParticleStrain

    x0 = np.column_stack([np.arange(10.0), np.zeros(10)])
    s = ParticleStrain().compute(x0, x0 * 1.01)
    assert s.degenerate.all() and np.isnan(s.max_shear).all()
    with pytest.raises(ValueError, match="`current`"):
        ParticleStrain().compute(x0, x0[:5])
    with pytest.raises(NotComputedError):
        _ = ParticleStrain().d2min


def test_first_peak_is_the_first_not_the_global_maximum():
    from pygranhet.analysis import FirstPeak

    e = np.linspace(0.0, 0.15, 601)
    q = 3e5 * np.exp(-(((e - 0.03) / 0.01) ** 2)) + 5e5 * np.exp(-(((e - 0.11) / 0.02) ** 2))
    q += np.random.default_rng(4).normal(0.0, 2e3, e.size)
    p = FirstPeak(smoothing_window=5).compute(e, q)
    # The sampling is 2.5e-4 in strain; noise of 2 kPa moves a peak by a few samples.
    assert abs(p.first_strain - 0.03) < 2e-3 and abs(p.global_strain - 0.11) < 2e-3
    assert p.first_stress < p.global_stress
    with pytest.raises(ValueError, match="`q`"):
        FirstPeak().compute(e, q[:-1])
    with pytest.raises(ValueError, match="`prominence_fraction`"):
        FirstPeak(prominence_fraction=1.5)


# The synthetic specimen of the first-peak tests: 601 rows on [0, 0.15] (spacing
# 2.5e-4). q loads to 300 kPa at 2 %, softens to 240 kPa at 3 %, hardens to the global
# 400 kPa at 12 % and falls to 380 kPa at 15 %; the volumetric strain (compression
# positive) has slope 312.5 (e - 0.01)(e - 0.09): its maximum at 1 %, the fastest
# dilatancy (-0.5) at 5 %; the sliding fraction rises as a logistic from 0.05 to 0.30
# centred on 2 %.
E = np.linspace(0.0, 0.15, 601)
DE = 0.15 / 600
Q = np.interp(E, [0.0, 0.02, 0.03, 0.12, 0.15], [0.0, 3.0e5, 2.4e5, 4.0e5, 3.8e5])
EV = 312.5 * (E**3 / 3 - 0.1 * E**2 / 2 + 0.0009 * E)
SLIDING = 0.05 + 0.25 / (1 + np.exp(-(E - 0.02) / 1e-3))


def test_first_peak_is_found_with_its_markers():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    from pygranhet.analysis import FirstPeak

    p = FirstPeak().compute(E, Q, volumetric=EV, sliding=SLIDING)
    # The kink at 2 % is sample 80: found exactly, with its 60 kPa drop to the dip.
    assert p.first["index"] == 80 and p.first_strain == pytest.approx(0.02, abs=1e-12)
    assert p.first_stress == pytest.approx(3.0e5, abs=1e-6)
    assert p.first["drop"] == pytest.approx(6.0e4, abs=1e-6)
    assert p.global_peak["index"] == 480 and p.global_stress == pytest.approx(4.0e5, abs=1e-6)
    assert p.threshold == pytest.approx(0.02 * 4.0e5, rel=1e-12)
    # The Rust tests bound the window-5 slope's bias at 4.6e-5: the onset moves by
    # under 1e-5 in strain, the fastest rate by under 1e-4.
    assert p.dilatancy_onset["strain"] == pytest.approx(0.01, abs=1e-5)
    assert p.dilatancy_onset["index"] == 40
    assert p.dilatancy_onset["value"] == pytest.approx(EV[40], abs=1e-12)
    assert p.max_dilatancy_rate["index"] == 200
    assert p.max_dilatancy_rate["value"] == pytest.approx(-0.5, abs=1e-4)
    # The logistic is symmetric about 2 %: the largest increase is a pair beside it.
    assert p.sliding_jump["strain"] == pytest.approx(0.02, abs=0.5 * DE + 1e-12)
    # An absolute threshold above the fraction's is the one used; one above the
    # 60 kPa drop (and the global peak's 20 kPa fall) leaves no first peak.
    assert FirstPeak(min_prominence=1e4).compute(E, Q).threshold == 1e4
    high = FirstPeak(min_prominence=7e4).compute(E, Q)
    assert high.first is None and high.first_strain is None and high.first_stress is None
    # Plot: curve, first peak, threshold bar, global peak, then the three markers.
    ax = p.plot()
    assert len(ax.lines) == 7
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [
        "first peak",
        "global peak",
        "onset of dilatancy",
        "max dilatancy rate",
        "sliding jump",
    ]
    ax = p.plot(color="C1", label="A")
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "A",
        "first peak A",
        "global peak A",
    ]
    assert "min_rows_before=10" in repr(p) and "min_prominence=None" in repr(p)


def test_first_peak_rejects_start_up_and_noise():
    from pygranhet.analysis import FirstPeak

    # A spike to 200 kPa at row 3 decaying onto the loading branch by row 8.
    q = Q.copy()
    q[:8] = [0.0, 7e4, 1.4e5, 2.0e5, 1.5e5, 1.0e5, 6e4, 4e4]
    assert FirstPeak(min_rows_before=3).compute(E, q).first["index"] == 3
    assert FirstPeak().compute(E, q).first["index"] == 80
    # A linear rise to 400 kPa with noise of +-3 kPa: a maximum falls by at most the
    # 6 kPa noise range before q exceeds it, below the 8 kPa threshold.
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = 4e5 * E / 0.15 + rng.uniform(-3e3, 3e3, E.size)
        assert FirstPeak().compute(E, q).first is None
        low = FirstPeak(prominence_fraction=0.0, min_prominence=1e3).compute(E, q)
        assert low.first is not None
    # Monotone: no first peak, the global peak at the end, no markers without series.
    p = FirstPeak().compute(E, 4e5 * (1 - np.exp(-E / 0.01)))
    assert p.first is None and p.global_peak["index"] == E.size - 1
    assert p.dilatancy_onset is None and p.max_dilatancy_rate is None and p.sliding_jump is None


def test_first_peak_bad_parameters_and_input():
    import pygranhet
    from pygranhet.analysis import FirstPeak

    for kwargs, name in [
        ({"smoothing_window": 2}, "smoothing_window"),
        ({"prominence_fraction": float("nan")}, "prominence_fraction"),
        ({"min_prominence": -1.0}, "min_prominence"),
        ({"min_prominence": float("inf")}, "min_prominence"),
        ({"min_rows_before": -1}, "min_rows_before"),
        ({"marker_window": 4}, "marker_window"),
    ]:
        # A scalar's error may index it (`min_prominence[0]`), as hetero-analysis does.
        with pytest.raises(pygranhet.AnalysisError, match=f"^`{name}"):
            FirstPeak(**kwargs)
    with pytest.raises(TypeError, match="`min_rows_before` must be an int"):
        FirstPeak(min_rows_before=2.5)
    with pytest.raises(ValueError, match="`volumetric`"):
        FirstPeak().compute(E, Q, volumetric=EV[:-1])
    with pytest.raises(pygranhet.AnalysisError, match="`strain`"):
        FirstPeak().compute(E[::-1], Q)
    with pytest.raises(pygranhet.AnalysisError, match=r"`sliding\[401\]` is not finite"):
        FirstPeak().compute(E, Q, sliding=np.where(E > 0.1, np.nan, 0.1))
    with pytest.raises(NotComputedError):
        _ = FirstPeak().threshold
    with pytest.raises(NotComputedError):
        _ = FirstPeak().dilatancy_onset


def test_replicate_spread_and_peak_statistics():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    import pygranhet
    from pygranhet.analysis import FirstPeak, ReplicatePeakStats, ReplicateSpread

    # Three linear curves on different grids (interpolation is exact on them); on the
    # common range [0.0005, 0.09] the spread is 3 kPa + max(0, 1 kPa - 4e4 e).
    ea = np.arange(101) * 0.001
    eb = 0.0005 + np.arange(68) * 0.0015
    ec = np.arange(101) * 0.0009
    a = lambda e: 1e5 + 1e6 * e  # noqa: E731
    s = ReplicateSpread().compute([(ea, a(ea)), (eb, a(eb) + 3e3), (ec, a(ec) - 1e3 + 4e4 * ec)])
    assert s.n_replicates == 3 and s.strain[0] == 0.0005 and s.strain[-1] == ec[-1]
    assert s.max == pytest.approx(3980.0, abs=1e-6) and s.strain_at_max == 0.0005
    assert s.median == pytest.approx(3000.0, abs=1e-6)
    np.testing.assert_allclose(s.spread, 3e3 + np.maximum(0.0, 1e3 - 4e4 * s.strain), atol=1e-6)
    assert len(s.plot().lines) == 3
    with pytest.raises(pygranhet.AnalysisError, match="`curves`"):
        ReplicateSpread().compute([(ea, a(ea))])
    with pytest.raises(NotComputedError):
        _ = ReplicateSpread().max

    st = ReplicatePeakStats().compute([(0.02, 3.0e5), (0.022, 3.1e5), (0.018, 2.9e5)])
    assert st.n == 3 and st.n_missing == 0
    assert st.mean_strain == pytest.approx(0.02, abs=1e-15)
    assert st.std_strain == pytest.approx(0.002, abs=1e-15)
    assert st.mean_stress == pytest.approx(3.0e5, abs=1e-9)
    assert st.std_stress == pytest.approx(1.0e4, abs=1e-9)
    assert st.sem_stress == pytest.approx(1.0e4 / np.sqrt(3), rel=1e-12)
    # From FirstPeak objects: one without a first peak is counted, not averaged.
    peaks = [FirstPeak().compute(E, Q), FirstPeak().compute(E, 4e5 * E)]
    st = ReplicatePeakStats().compute(peaks)
    assert (st.n, st.n_missing) == (1, 1) and st.mean_stress == pytest.approx(3.0e5, abs=1e-6)
    assert np.isnan(st.std_stress)
    with pytest.raises(pygranhet.AnalysisError, match="`peaks`"):
        ReplicatePeakStats().compute([])


def test_peak_regression_recovers_a_known_line_and_plots():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    from pygranhet.analysis import FirstPeak, ParticleStrain, PeakRegression

    h = np.array([0.8, 1.0, 1.2, 1.4, 1.6, 1.8])
    r = PeakRegression().compute(h, 6e5 - 1.5e5 * h)
    assert r.slope == pytest.approx(-1.5e5, rel=1e-12)
    assert r.intercept == pytest.approx(6e5, rel=1e-12)
    assert r.r_squared == pytest.approx(1.0) and r.slope_se < 1e-6
    assert len(r.plot().lines) == 2
    e = np.linspace(0, 0.1, 101)
    ax = FirstPeak().compute(e, np.sin(30 * e) + 2 * e).plot()
    # The curve, the first peak, the bar of the threshold below it, the global peak.
    assert len(ax.lines) == 4
    x0 = np.random.default_rng(0).uniform(0, 1, (50, 2))
    ax = ParticleStrain().compute(x0, 1.01 * x0).plot(0.01, field="volumetric")
    assert len(ax.collections[0].get_paths()) == 50


def compressed_box(seed=1, friction=0.3):
    """A perturbed hexagonal packing of 16 x 16 disks squeezed by four walls and
    damped to rest: contacts everywhere, walls loaded."""
    rng = np.random.default_rng(seed)
    n, s = 16, 0.0098
    row = s * np.sqrt(3) / 2
    pos = np.array(
        [[(i + 0.6 + 0.5 * (j % 2)) * s, (j + 0.6) * row] for j in range(n) for i in range(n)]
    )
    pos += rng.uniform(-2e-4, 2e-4, pos.shape)
    radii = rng.uniform(0.0049, 0.0051, len(pos))
    box = ((0.0, 0.0), ((n + 0.7) * s, (n + 0.1) * row))
    (x0, y0), (x1, y1) = box
    walls = [((x0, y0), (0, 1)), ((x0, y1), (0, -1)), ((x0, y0), (1, 0)), ((x1, y0), (-1, 0))]
    sim = pygranhet.Simulation(pos, radii, friction=friction, walls=walls, local_damping=0.7)
    for _ in range(100):
        sim.run(500)
        if sim.stats()["unbalanced_ratio"] < 1e-4:
            break
    return sim, box


def test_love_weber_stress_of_a_packing_at_rest_equals_the_wall_stress():
    from pygranhet.analysis import RegionStress

    sim, ((x0, y0), (x1, y1)) = compressed_box()
    assert sim.stats()["unbalanced_ratio"] < 1e-4
    area = (x1 - x0) * (y1 - y0)
    s = RegionStress().compute(sim.positions, sim.contacts(), area=area)
    f = sim.wall_forces()
    # Walls: bottom, top, left, right; compression positive.
    sxx = 0.5 * (f[3, 0] - f[2, 0]) / (y1 - y0)
    syy = 0.5 * (f[1, 1] - f[0, 1]) / (x1 - x0)
    # At an unbalanced ratio of 1e-4 the residual forces change the sum by far less
    # than 1e-3; the walls sit a fraction of an overlap from the box edges (0.5 %).
    assert s.tensor[0, 0] == pytest.approx(sxx, rel=5e-3)
    assert s.tensor[1, 1] == pytest.approx(syy, rel=5e-3)
    assert abs(s.antisymmetric) < 1e-3 * s.p
    assert s.p == pytest.approx(0.5 * (s.sigma1 + s.sigma3)) and s.n_particles == 256
    with pytest.raises(ValueError, match="exactly one"):
        RegionStress().compute(sim.positions, sim.contacts())


def test_force_chains_are_consistent_and_plot():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    from pygranhet.analysis import ForceChains

    sim, _ = compressed_box(seed=3)
    fc = ForceChains().compute(sim.positions, sim.radii, sim.contacts())
    assert len(fc.chains) > 0
    members = np.concatenate(fc.chains)
    assert len(members) == len(set(members.tolist())), "a particle is in one chain at most"
    assert all(len(c) >= 3 for c in fc.chains)
    assert fc.fraction_in_chains == pytest.approx(len(members) / len(sim))
    for k, chain in enumerate(fc.chains):
        assert (fc.chain_of[chain] == k).all()
    assert len(fc.plot().lines) == len(fc.chains)
    with pytest.raises(ValueError, match="`pairs`"):
        fc.compute(
            sim.positions,
            sim.radii,
            {"pairs": [[0.5, 1.0]], "points": [[0, 0]], "forces": [[0, 0]]},
        )
    with pytest.raises(ValueError, match="`contacts` needs"):
        fc.compute(sim.positions, sim.radii, {"pairs": [[0, 1]]})


def test_couple_stress_size_study_curves():
    from pygranhet.analysis import CoupleStressSize

    sim, box = compressed_box(seed=2)
    cs = CoupleStressSize(n_radii=10, n_centres=20).compute(
        sim.positions, sim.radii, sim.contacts(), box
    )
    assert cs.radii.shape == (10,) and cs.j_of_mean.shape == (10,)
    assert cs.ratio[0] == pytest.approx(1.0)
    # The invariant of the average cannot exceed the average of the invariant (J is
    # convex in mu): Jensen's inequality, to rounding.
    assert np.all(cs.j_of_mean <= cs.mean_of_j * (1 + 1e-12))
    size = cs.characterization_size_over_d
    assert size is None or size >= 1.0
    with pytest.raises(ValueError, match="`threshold`"):
        CoupleStressSize(threshold=2.0)


def test_a_synthetic_band_is_found_with_its_inclination():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    from pygranhet.analysis import ShearBand

    rng = np.random.default_rng(8)
    pos = rng.uniform(0.0, 1.0, (4000, 2))
    # A band at 60 degrees through the centre, 0.06 wide, ten times the background.
    t = np.radians(60.0)
    dist = np.abs((pos[:, 0] - 0.5) * np.sin(t) - (pos[:, 1] - 0.5) * np.cos(t))
    shear = 0.01 * rng.uniform(0.9, 1.1, 4000) + np.where(dist < 0.03, 0.1, 0.0)
    # Radii of a packing this dense (spacing 1/sqrt(4000) = 0.016 m).
    band = ShearBand().compute(pos, 0.008, shear)
    # The mask is the strip: principal axis within 2 degrees, thickness ~ its width.
    assert abs(band.inclination - 60.0) < 2.0
    assert 0.04 < band.thickness < 0.08
    assert band.mode == "single_band"
    assert band.mask.sum() == band.n_band and band.n_band > 100
    assert band.plot() is not None


def test_consistency_of_proportional_and_independent_fields():
    from pygranhet.analysis import Consistency

    rng = np.random.default_rng(9)
    pos = rng.uniform(0.0, 1.0, (3000, 2))
    h = rng.uniform(0.5, 2.0, 3000)
    box = ((0.0, 0.0), (1.0, 1.0))
    same = Consistency().compute(pos, h, 0.01 * h, box)
    assert same.pearson == pytest.approx(1.0, abs=1e-12)
    assert same.spearman == pytest.approx(1.0, abs=1e-12)
    other = Consistency().compute(pos, h, rng.uniform(0.0, 1.0, 3000), box)
    # Independent fields: |r| within 4 standard errors (1/sqrt(3000) = 0.018) of 0.
    assert abs(other.pearson) < 0.075 and abs(other.spearman) < 0.075
    with pytest.raises(ValueError, match="`nx`"):
        Consistency(nx=0)


def _band_run(half_widths, shear=0.05, angle_deg=60.0):
    """A RunFile of synthetic snapshots: a hexagonal lattice inside a disk of radius
    0.25 m (so the band, clipped by the specimen, stays symmetric about its axis),
    sheared by ``shear`` in a strip through the centre at ``angle_deg`` whose half
    width grows as ``half_widths``; outside the strip the lattice moves rigidly."""
    from pygranhet.files import RunFile, Snapshot

    n = 60
    pos0 = np.array(
        [
            [i * D + (D / 2 if j % 2 else 0.0), j * D * np.sqrt(3) / 2]
            for j in range(n)
            for i in range(n)
        ]
    )
    c = pos0.mean(axis=0)
    pos0 = pos0[np.hypot(*(pos0 - c).T) < 0.25]
    rad = np.full(len(pos0), D / 2)
    a = np.radians(angle_deg)
    along, across = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])

    def snap(k, pos, strain, phase):
        return Snapshot(f"{k:06d}", f"s{k}", k, 0.0, phase, strain, pos, rad, 0)

    snaps = [snap(0, pos0, float("nan"), "consolidate"), snap(1, pos0, 0.0, "shear")]
    for k, w in enumerate(half_widths, start=2):
        s = (pos0 - c) @ across
        pos = pos0 + shear * np.clip(s, -w, w)[:, None] * along
        phase = "done" if k == len(half_widths) + 1 else "shear"
        snaps.append(snap(k, pos, 0.01 * (k - 1), phase))
    return RunFile("synthetic", "", 0, "complete", {}, snaps, np.zeros(0, np.uint64))


def test_band_track_follows_a_growing_band():
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    from pygranhet.analysis import BandTrack, ParticleStrain, ShearBand

    half = [0.015, 0.03, 0.045]
    run = _band_run(half)
    # Inside the strip the maximum shear is exactly the applied 0.05 and outside 0;
    # half of it separates the two whatever the band's share of the specimen.
    track = ShearBand(threshold=0.025).track(run)
    assert list(track.labels) == ["s2", "s3", "s4"]
    np.testing.assert_array_equal(track.axial_strain, [0.01, 0.02, 0.03])
    # The band's orientation is the circular mean of the local axes of 5-diameter
    # neighbourhoods along it, each a few lattice rows across: 60 deg to within 1 deg
    # (measured 0.57 deg at worst, on the narrowest strip).
    assert np.all(np.abs(track.inclination - 60.0) < 1.0), track.inclination
    # Thickness sqrt(12) std across the axis = the strip's width 2w for a uniform
    # strip; the mask resolves each edge to about half a lattice row, so 0.75 D.
    assert np.all(np.abs(track.thickness - 2 * np.array(half)) < 0.75 * D)
    assert np.all(np.diff(track.thickness) > 0) and np.all(np.diff(track.n_band) > 0)
    assert set(track.modes) <= {"single_band", "crossing_bands", "diffuse_bulging"}
    # The track is ShearBand of each snapshot's strain from the reference, exactly.
    ref = run.shear_snapshots()[0]
    for k, snap in enumerate(run.shear_snapshots()[1:]):
        e = ParticleStrain().compute(ref.positions, snap.positions).max_shear
        np.testing.assert_array_equal(track.max_shear[k], e)
        band = ShearBand(threshold=0.025).compute(snap.positions, snap.radii, e)
        np.testing.assert_array_equal(track.masks[k], band.mask)
        assert track.inclination[k] == band.inclination
        assert track.thickness[k] == band.thickness
    for field in ("inclination", "thickness"):
        ax = track.plot(field=field, label="synthetic")
        assert len(ax.lines) == 1 and len(ax.lines[0].get_xdata()) == 3
        assert band.mark(ax) is ax and len(ax.lines) == 4
    # The default threshold, Otsu's split of the distribution, finds the band however
    # wide; mean + 2 std finds none once the strip holds more than about a fifth of
    # the specimen (the strip inflates the std): NaN, not an error.
    default = BandTrack().compute(run)
    assert np.all(np.abs(default.inclination - 60.0) < 1.0), default.inclination
    # Its masks differ from half the applied strain's only at the strip's edges,
    # where the fitted strain is in between (a few particles of 2266).
    for a, b in zip(default.masks, track.masks, strict=True):
        assert np.count_nonzero(a != b) <= 5
    k_std = BandTrack(k_std=2.0).compute(run)
    assert np.isfinite(k_std.inclination[0]) and np.isnan(k_std.inclination[-1])


def test_band_track_rejects_what_it_cannot_track():
    from pygranhet.analysis import BandTrack

    track = BandTrack()
    with pytest.raises(NotComputedError, match="compute"):
        _ = track.inclination
    with pytest.raises(TypeError, match="RunFile"):
        track.compute([np.zeros((3, 2))])
    run = _band_run([0.02])
    with pytest.raises(ValueError, match="no snapshot after"):
        track.compute(run, reference="s2")
    no_shear = _band_run([0.02])
    no_shear.snapshots[1:] = []
    with pytest.raises(ValueError, match="no snapshot of the shearing"):
        track.compute(no_shear)
    with pytest.raises(KeyError, match="no snapshot labelled"):
        track.compute(run, reference="missing")
    with pytest.raises(ValueError, match="`field`"):
        track.compute(run).plot(field="width")
    with pytest.raises(ValueError, match="`k_std`"):
        BandTrack(k_std=-1.0)


def test_the_fabric_of_a_sheared_specimen_turns_to_the_loading_axis(tmp_path):
    from pygranhet.analysis import Fabric

    out = tmp_path / "f.h5"
    scene = tmp_path / "f.toml"
    scene.write_text(
        "[specimen]\nwidth = 0.1\nheight = 0.15\n[test]\nfinal_strain = 0.04\n"
        "[output]\nsnapshot_strains = [0.0, 0.04]\n"
    )
    pygranhet.biaxial(out, scene=scene, progress=False)
    run = pygranhet.open(out)
    ref, last = run.shear_snapshots()[0], run.shear_snapshots()[-1]
    f0 = Fabric().compute(ref.positions, run.contacts(ref))
    f1 = Fabric().compute(last.positions, run.contacts(last))
    w1 = Fabric(force_weighted=True).compute(last.positions, run.contacts(last))
    assert f0.n_contacts == len(run.contacts(ref)["pairs"])
    assert np.trace(f0.tensor) == pytest.approx(1.0, abs=1e-12)
    # Compression along y: contacts gather along the loading axis (90 degrees), the
    # strong ones more so (the force-weighted fabric).
    assert f1.anisotropy > f0.anisotropy
    assert abs(f1.direction_deg - 90.0) < 30.0
    assert w1.anisotropy > f1.anisotropy
    assert f0.angles_deg.min() >= 0.0 and f0.angles_deg.max() < 180.0
    import matplotlib

    matplotlib.use("Agg")
    ax = f1.plot()
    assert len(ax.patches) == 36
    assert any("a = " in t.get_text() for t in ax.get_legend().get_texts())


def _small_band_field(angles_deg, width, seed=0):
    """A 390-disk jittered lattice of unit disks (15 x 26) and a strain field: a
    background |N(0, 0.01)| + 0.002 and 0.05 (1 + 0.3 N) on strips of `width` through
    the centre (the synthetic fields of hetero-analysis's tests, from numpy)."""
    rng = np.random.default_rng(seed)
    j, i = np.divmod(np.arange(15 * 26), 15)
    pos = np.column_stack([i + 0.5 * (j % 2), j * np.sqrt(3) / 2])
    pos = pos + rng.uniform(-0.1, 0.1, pos.shape)
    c = pos.mean(axis=0)
    inside = np.zeros(len(pos), bool)
    for a in np.radians(angles_deg):
        across = (pos[:, 0] - c[0]) * -np.sin(a) + (pos[:, 1] - c[1]) * np.cos(a)
        inside |= np.abs(across) < width / 2
    background = np.abs(rng.normal(0, 0.01, len(pos))) + 0.002
    band = np.maximum(0.05 * (1 + 0.3 * rng.normal(size=len(pos))), 0.01)
    return pos, np.full(len(pos), 0.5), np.where(inside, band, background), inside


def test_shear_band_tells_conjugate_bands_apart_on_a_small_specimen():
    from pygranhet.analysis import ShearBand

    for deg, sense in ((60.0, "rising"), (120.0, "falling")):
        pos, rad, eps, truth = _small_band_field([deg], 3.0)
        b = ShearBand().compute(pos, rad, eps)
        assert b.mode == "single_band"
        # Within 3 degrees (measured within 1), and the conjugates apart: 60 is
        # rising (/), 120 falling (\), both dipping 60 degrees.
        assert abs(b.inclination - deg) < 3.0, b.inclination
        assert b.sense == sense and abs(b.dip - 60.0) < 3.0
        np.testing.assert_allclose(b.inclinations[:1], [b.inclination])
        # The mask is the strip (precision and recall at least 0.85; measured 0.99 and
        # 0.92);
        # the band is the mask's particles along the inclination.
        hit = np.count_nonzero(b.mask & truth)
        assert hit / b.mask.sum() > 0.85 and hit / truth.sum() > 0.85
        assert b.band.sum() >= 0.8 * b.mask.sum() and not np.any(b.band & ~b.mask)
        # sqrt(12) std across a 3-wide strip of lattice rows.
        assert 2.0 < b.thickness < 4.5, b.thickness
        # mean + 2 std, the std inflated by the strip, keeps under half of it.
        old = ShearBand(k_std=2.0).compute(pos, rad, eps)
        assert np.count_nonzero(old.mask & truth) / truth.sum() < 0.5
    # Crossing bands: both orientations; background only: no band, no inclination.
    pos, rad, eps, _ = _small_band_field([60.0, 120.0], 3.0, seed=2)
    b = ShearBand().compute(pos, rad, eps)
    assert b.mode == "crossing_bands"
    assert sorted(np.round(b.inclinations / 10) * 10) == [60.0, 120.0], b.inclinations
    pos, rad, eps, _ = _small_band_field([], 3.0, seed=3)
    b = ShearBand().compute(pos, rad, eps)
    assert b.mode == "diffuse_bulging" and b.inclination is None and b.sense is None
    assert not b.band.any() and b.thickness is None
    with pytest.raises(ValueError, match="at most one of `k_std` and `threshold`"):
        ShearBand(k_std=2.0, threshold=0.1)


def test_region_stress_by_area_is_the_runs_interior_stress(tmp_path):
    """`RegionStress(weighting="area")` on a snapshot's contacts gives the engine's
    `interior_*` columns of the same step to round-off; the centre rule differs by the
    disks the region's edges cut."""
    import tomllib

    import pygranhet
    from pygranhet.analysis import RegionStress

    out = tmp_path / "run.h5"
    keys = {"specimen.width": 0.08, "specimen.height": 0.12, "test.final_strain": 0.002}
    pygranhet.biaxial(out, overrides=keys, progress=False)
    run = pygranhet.open(out)
    snap = run.shear_snapshots()[0]
    (row,) = np.flatnonzero(run.timeseries["step"] == snap.step)
    scene = tomllib.loads(run.scene)
    d = scene["specimen"]["radius_min"] + scene["specimen"]["radius_max"]
    m = d * scene["test"]["interior_margin_diameters"]
    (x0, y0), (x1, y1) = run.box(snap)
    # The interior's margins: the diameters given, at most a quarter of the side
    # (`BiaxialConfig::interior_margins`).
    mx, my = min(m, 0.25 * (x1 - x0)), min(m, 0.25 * (y1 - y0))
    rect = ((x0 + mx, y0 + my), (x1 - mx, y1 - my))
    contacts = run.contacts(snap)
    area = RegionStress(weighting="area").compute(
        snap.positions, contacts, rect=rect, radii=snap.radii
    )
    for (a, b), col in (((0, 0), "interior_xx"), ((1, 1), "interior_yy")):
        assert area.tensor[a, b] == pytest.approx(run.timeseries[col][row], rel=1e-12)
    centre = RegionStress().compute(snap.positions, contacts, rect=rect)
    assert abs(centre.tensor[1, 1] / area.tensor[1, 1] - 1) > 1e-3
    with pytest.raises(ValueError, match="needs the particles' `radii`"):
        RegionStress(weighting="area").compute(snap.positions, contacts, rect=rect)
    with pytest.raises(pygranhet.AnalysisError, match='`weighting` is invalid: must be "centre"'):
        RegionStress(weighting="areas")


def test_force_chain_parameters_take_the_engines_range():
    """Python accepts what hetero-analysis accepts, no more: `max_angle_deg` in
    (0, 90) (90 passed in Python and failed in Rust once); the check is Rust's."""
    from pygranhet.analysis import ForceChains

    sim, _ = compressed_box(seed=3)
    for bad in (0.0, 90.0, 120.0):
        with pytest.raises(
            pygranhet.AnalysisError, match=r"`max_angle_deg` is invalid: .* \(0, 90\)"
        ):
            ForceChains(max_angle_deg=bad)
    fc = ForceChains(max_angle_deg=89.9).compute(sim.positions, sim.radii, sim.contacts())
    assert len(fc.chains) >= 1


def test_analysis_defaults_are_declared_once_in_rust():
    """Every default parameter of an analysis, in its Python class and in the binding
    function it calls, is hetero-analysis's own `Default` (`_native.analysis_defaults`):
    a default changed in Rust reaches Python, and one changed elsewhere fails here."""
    import inspect

    from pygranhet import _native, analysis

    classes = {
        "heterogeneity": (analysis.Heterogeneity, _native.heterogeneity),
        "packing": (analysis.PackingStructure, _native.packing_structure),
        "strain": (analysis.ParticleStrain, _native.particle_strain),
        "force_chains": (analysis.ForceChains, _native.force_chains),
        "first_peak": (analysis.FirstPeak, _native.find_peaks),
        "couple_stress": (analysis.CoupleStressSize, _native.couple_stress_size_study),
        "shear_band": (analysis.ShearBand, _native.shear_band),
        "consistency": (analysis.Consistency, _native.consistency),
        "stress": (analysis.RegionStress, _native.love_weber_stress),
    }
    assert set(classes) == set(analysis.DEFAULTS)
    for name, (cls, binding) in classes.items():
        py = inspect.signature(cls).parameters
        rs = inspect.signature(binding).parameters
        for param, value in analysis.DEFAULTS[name].items():
            assert py[param].default == value, (name, param, "Python")
            assert rs[param].default == value, (name, param, "binding")
    band_track = inspect.signature(analysis.BandTrack).parameters
    track = inspect.signature(analysis.ShearBand.track).parameters
    assert band_track["n_neighbors"].default == analysis.DEFAULTS["strain"]["n_neighbors"]
    assert track["n_neighbors"].default == analysis.DEFAULTS["strain"]["n_neighbors"]
    for param, value in analysis.DEFAULTS["shear_band"].items():
        assert band_track[param].default == value, ("BandTrack", param)
