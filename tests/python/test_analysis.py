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
    assert len(ax.lines) == 3
    x0 = np.random.default_rng(0).uniform(0, 1, (50, 2))
    ax = ParticleStrain().compute(x0, 1.01 * x0).plot(0.01, field="volumetric")
    assert len(ax.collections[0].get_paths()) == 50
