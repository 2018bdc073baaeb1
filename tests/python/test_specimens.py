"""The specimen builders of pygranhet.specimens: the engine's own generation, the
packing a biaxial run of the same keys and seed tests."""

from __future__ import annotations

import numpy as np
import pytest

import pygranhet
from pygranhet import specimens
from pygranhet.analysis import Heterogeneity


def test_a_consolidated_specimen_is_the_biaxial_runs_own_bit_for_bit(tmp_path) -> None:
    keys = {"specimen.width": 0.06, "specimen.height": 0.09, "test.final_strain": 0.002}
    p = specimens.generate(overrides=keys, seed=4, until="consolidated")
    assert p.phase == "shear"
    out = tmp_path / "r.h5"
    pygranhet.biaxial(out, overrides=keys, seed=4, progress=False)
    ref = pygranhet.open(out).shear_snapshots()[0]
    np.testing.assert_array_equal(p.positions, ref.positions)
    np.testing.assert_array_equal(p.radii, ref.radii)
    assert p.step == ref.step
    assert p.box == pygranhet.open(out).box(ref)


def test_the_families_reach_their_ends_of_heterogeneity() -> None:
    lattice = specimens.hexagonal(0.1, 0.1, perturbation=0.02, seed=1)
    rnd = specimens.random(0.1, 0.1, seed=1)
    poly = specimens.polydisperse(0.1, 0.1, spread=0.2, seed=1)
    assert lattice.phase == rnd.phase == "consolidate"
    h = {
        k: Heterogeneity().compute(p.positions, p.radii, p.box).mean_h_r
        for k, p in (("lattice", lattice), ("random", rnd), ("poly", poly))
    }
    # The measured map (docs/study.md): about 0.002, 0.2 and 0.5.
    assert h["lattice"] < 0.05 < h["random"] < h["poly"], h
    r = poly.radii
    assert 0.004 - 1e-12 <= r.min() and r.max() <= 0.006 + 1e-12 and np.ptp(r) > 0.0015
    # Equal disks; the expansion scales them to the target porosity, so the radius ends
    # within a fraction of a per cent of the nominal one.
    assert np.ptp(rnd.radii) == 0.0 and abs(rnd.radii[0] / 0.005 - 1) < 2e-3
    assert "Packing(n=" in repr(rnd) and len(repr(rnd)) < 200
    assert 0.0 < rnd.porosity < 0.3


def test_bad_builder_arguments_name_the_key() -> None:
    with pytest.raises(pygranhet.SceneError, match="specimen.perturbation"):
        specimens.hexagonal(0.1, 0.1, perturbation=0.9)
    with pytest.raises(ValueError, match="`spread`"):
        specimens.polydisperse(0.1, 0.1, spread=1.5)
    with pytest.raises(ValueError, match="`until`"):
        specimens.generate(until="sheared")
