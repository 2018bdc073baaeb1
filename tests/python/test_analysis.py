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
