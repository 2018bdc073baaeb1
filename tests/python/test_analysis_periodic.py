"""pygranhet.analysis across periodic sides: the ``periodic=`` box of Heterogeneity,
ParticleStrain, RegionStress, ForceChains and CoupleStressSize, and the ``images`` and
``periodic`` a Simulation reports for them.

Tolerances: a translation by a fraction of the box moves coordinates of up to ~0.1 m
by amounts that are not float multiples of them, so each wrapped coordinate carries
about ``eps * 0.1 m ~ 2e-17 m`` of rounding, ~5e-15 relative on the ~5e-3 m arms and
~1e-2 m branch vectors; sums over a few hundred contacts stay far below the 1e-12
asserted (1e-11 for the couple-stress curves, squares of sums that cancel as the
circles grow)."""

import numpy as np
import pytest

import pygranhet
from pygranhet.analysis import (
    CoupleStressSize,
    ForceChains,
    Heterogeneity,
    ParticleStrain,
    RegionStress,
)

R = 0.005


def pair(x0, x1):
    """Two disks of radius 5 mm 1 mm apart from touching, in periodic_x = (0, 0.1),
    after one step (the contacts carry the forces of a step)."""
    sim = pygranhet.Simulation(
        [[x0, 0.05], [x1, 0.05]],
        [R, R],
        friction=0.0,
        local_damping=0.0,
        rotation=False,
        periodic_x=(0.0, 0.1),
    )
    sim.run(1)
    return sim


def test_issue_pair_across_a_periodic_side_has_the_stress_of_the_pair_inside():
    arm = R - 0.5e-3  # centre to contact point
    inside = pair(0.05 - arm, 0.05 + arm)
    across = pair(arm, 0.1 - arm)
    assert across.periodic == ((0.0, 0.1), None)
    c = across.contacts()
    # Particle 0 touches the image of 1 one box length to the left; the point is at 0's
    # side of the box.
    assert c["images"].tolist() == [[-1, 0]] and c["images"].dtype == np.int64
    assert abs(c["points"][0, 0]) < 1e-12
    want = RegionStress().compute(inside.positions, inside.contacts(), area=0.01)
    got = RegionStress().compute(across.positions, c, area=0.01, periodic=across.periodic)
    # Compression positive, Pa (the issue's +7,136 Pa inside).
    assert want.tensor[0, 0] == pytest.approx(7136.2, abs=0.1)
    np.testing.assert_allclose(got.tensor, want.tensor, rtol=0, atol=1e-12 * 7136.2)
    assert got.p == pytest.approx(want.p, rel=1e-12)
    # The issue's wrong number, without the box (images dropped, so nothing can tell).
    blind = {k: v for k, v in c.items() if k != "images"}
    wrong = RegionStress().compute(across.positions, blind, area=0.01)
    assert round(float(wrong.tensor[0, 0])) == -71921
    # Without `periodic` the contacts' images stop the silent mistake.
    with pytest.raises(ValueError, match="`periodic`"):
        RegionStress().compute(across.positions, c, area=0.01)
    # A rectangle across the side holds both disks.
    rect = ((-0.01, 0.04), (0.01, 0.06))
    s = RegionStress().compute(across.positions, c, rect=rect, periodic=across.periodic)
    assert s.n_particles == 2
    assert s.tensor[0, 0] * 4e-4 == pytest.approx(want.tensor[0, 0] * 0.01, rel=1e-12)


def test_simulation_reports_its_periodic_box_and_contact_images():
    sim = pygranhet.Simulation([[0.0, 0.0], [0.0099, 0.0]], [R, R])
    sim.run(1)
    assert sim.periodic == (None, None)
    c = sim.contacts()
    assert c["images"].shape == (1, 2) and not c["images"].any()
    alone = pygranhet.Simulation([[0.0, 0.0]], [R], periodic_y=(-1.0, 1.0))
    assert alone.periodic == (None, (-1.0, 1.0))
    assert alone.contacts()["images"].shape == (0, 2)


def hex_packing(n=12, spacing=0.0099, jitter=5e-5, seed=3):
    """A hexagonal packing periodic in x and y (the lattice of test_simulation), its
    positions wrapped into the box ``(0, Lx) x (0, Ly)``."""
    rng = np.random.default_rng(seed)
    row = spacing * np.sqrt(3) / 2
    pos = np.array(
        [
            [(i + 0.25 + 0.5 * (j % 2)) * spacing, (j + 0.5) * row]
            for j in range(n)
            for i in range(n)
        ]
    )
    pos += rng.uniform(-jitter, jitter, pos.shape)
    length = np.array([n * spacing, n * row])
    return pos % length, length


def periodic_of(length):
    return ((0.0, float(length[0])), (0.0, float(length[1])))


def translate(x, shift, length):
    return (np.asarray(x) + shift) % length


@pytest.fixture(scope="module")
def loaded():
    """An engine packing under way: periodic, frictional, after 300 steps (normal and
    tangential forces, contacts across both sides)."""
    pos, length = hex_packing()
    sim = pygranhet.Simulation(
        pos, np.full(len(pos), R), periodic_x=(0.0, length[0]), periodic_y=(0.0, length[1])
    )
    sim.run(300)
    c = sim.contacts()
    assert (c["images"] != 0).any(axis=1).sum() >= 12
    return sim, length


def translated_contacts(contacts, shift, length):
    return {
        "pairs": contacts["pairs"],
        "points": translate(contacts["points"], shift, length),
        "forces": contacts["forces"],
    }


def test_region_stress_and_force_chains_are_unchanged_by_a_periodic_translation(loaded):
    sim, length = loaded
    shift = np.array([0.41, 0.73]) * length
    pos, c = sim.positions, sim.contacts()
    pos2, c2 = translate(pos, shift, length), translated_contacts(c, shift, length)
    per = sim.periodic
    area = float(length[0] * length[1])
    a = RegionStress().compute(pos, c, area=area, periodic=per)
    b = RegionStress().compute(pos2, c2, area=area, periodic=per)
    assert a.p > 0
    np.testing.assert_allclose(b.tensor, a.tensor, rtol=0, atol=1e-12 * np.abs(a.tensor).max())
    # Without the box the translated packing's arms across the new sides span the box.
    wrong = RegionStress().compute(pos2, c2, area=area)
    assert np.abs(wrong.tensor - a.tensor).max() > 0.1 * a.p

    fa = ForceChains().compute(pos, sim.radii, c, periodic=per)
    fb = ForceChains().compute(pos2, sim.radii, c2, periodic=per)
    assert len(fa.chains) >= 3
    assert [ch.tolist() for ch in fa.chains] == [ch.tolist() for ch in fb.chains]
    np.testing.assert_array_equal(fa.chain_of, fb.chain_of)
    np.testing.assert_allclose(fb.lengths, fa.lengths, rtol=1e-12)
    assert fa.fraction_in_chains == fb.fraction_in_chains


def test_couple_stress_size_is_unchanged_by_a_periodic_translation(loaded):
    sim, length = loaded
    shift = np.array([0.66, 0.27]) * length
    centres = np.random.default_rng(1).uniform(0, 1, (10, 2)) * length
    pos, c = sim.positions, sim.contacts()
    a = CoupleStressSize(n_radii=8, centres=centres).compute(
        pos, sim.radii, c, periodic=sim.periodic
    )
    b = CoupleStressSize(n_radii=8, centres=translate(centres, shift, length)).compute(
        translate(pos, shift, length),
        sim.radii,
        translated_contacts(c, shift, length),
        periodic=sim.periodic,
    )
    # The circles reach half the shorter periodic length, across the sides.
    assert a.radii[-1] == pytest.approx(0.5 * length.min(), rel=1e-15)
    assert a.j_of_mean[0] > 0
    np.testing.assert_allclose(b.j_of_mean, a.j_of_mean, rtol=1e-11)
    np.testing.assert_allclose(b.mean_of_j, a.mean_of_j, rtol=1e-11)
    assert a.characterization_size == b.characterization_size


def test_heterogeneity_is_unchanged_by_a_periodic_translation_and_relabelling():
    pos, length = hex_packing(jitter=4e-4)
    per = periodic_of(length)
    h = Heterogeneity().compute(pos, R, periodic=per)
    # Whole shells everywhere, the particles at the sides included.
    assert h.n_included == len(pos) and 0.02 < h.mean_h_t < 1
    order = np.random.default_rng(4).permutation(len(pos))
    g = Heterogeneity().compute(
        translate(pos, [0.38, 0.91] * length, length)[order], R, periodic=per
    )
    np.testing.assert_allclose(g.h_r, h.h_r[order], rtol=0, atol=1e-12)
    np.testing.assert_allclose(g.h_t, h.h_t[order], rtol=0, atol=1e-12)
    # Without the box the shells at the sides are cut.
    open_ = Heterogeneity().compute(pos, R)
    assert np.abs(open_.h_t - h.h_t).max() > 0.5
    # A perfect periodic lattice: zero at every particle.
    lattice, length = hex_packing(jitter=0.0)
    z = Heterogeneity().compute(lattice, R, periodic=periodic_of(length))
    assert np.abs(z.h_r).max() < 1e-12 and np.abs(z.h_t).max() < 1e-12


def test_particle_strain_recovers_an_affine_map_across_periodic_sides():
    x0, length = hex_packing(jitter=4e-4)
    f = np.diag([1.01, 0.98])
    box1 = f.diagonal() * length
    x1 = translate(x0 @ f.T, [0.3, 0.6] * box1, box1)
    s = ParticleStrain().compute(
        x0, x1, periodic=periodic_of(length), current_periodic=periodic_of(box1)
    )
    assert not s.degenerate.any()
    np.testing.assert_allclose(
        s.deformation_gradient, np.broadcast_to(f, (len(x0), 2, 2)), atol=1e-12
    )
    assert s.d2min.max() < 1e-26
    np.testing.assert_allclose(s.volumetric, -0.01, atol=1e-12)
    # Without the boxes the neighbourhoods cut by the wrap give nonsense.
    wrong = ParticleStrain().compute(x0, x1)
    assert (np.abs(wrong.deformation_gradient - f).max(axis=(1, 2)) > 0.5).sum() > 20


def test_bad_periodic_boxes_are_named():
    pos, length = hex_packing()
    for bad, kind in [
        ((0.0, 0.1), TypeError),
        (((0.0, 0.1),), TypeError),
        ("xy", TypeError),
        (((0.0, "a"), None), TypeError),
        (((0.1, 0.0), None), ValueError),
        ((None, (0.0, np.nan)), ValueError),
    ]:
        with pytest.raises(kind, match="`periodic`"):
            Heterogeneity().compute(pos, R, periodic=bad)
        with pytest.raises(kind, match="`periodic`"):
            RegionStress().compute(
                pos,
                {"pairs": [[0, 1]], "points": [[0, 0]], "forces": [[0, 0]]},
                area=1.0,
                periodic=bad,
            )
    with pytest.raises(ValueError, match="`current_periodic`"):
        ParticleStrain().compute(
            pos, pos, periodic=periodic_of(length), current_periodic=((0, 1), None)
        )
    with pytest.raises(ValueError, match="`current_periodic`"):
        ParticleStrain().compute(pos, pos, current_periodic=periodic_of(length))
    # The native layer names the argument too, and refuses a box too small for the shell.
    with pytest.raises(pygranhet.AnalysisError, match="`periodic`"):
        pygranhet._native.heterogeneity(pos, np.full(len(pos), R), periodic=((1.0, 0.0), None))
    with pytest.raises(pygranhet.AnalysisError, match="`periodic`"):
        # Seven points on a diagonal of a 0.1 m box: particle 0's sixth neighbour is
        # 0.061 m away, beyond half the box.
        diagonal = np.array([[i, i] for i in range(7)]) * 0.0143
        Heterogeneity().compute(diagonal, R, periodic=((0.0, 0.1), (0.0, 0.1)))
    with pytest.raises(ValueError, match="`centres`"):
        CoupleStressSize(centres=np.zeros((0, 2)))
