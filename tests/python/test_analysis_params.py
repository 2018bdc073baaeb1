"""Analysis parameters are checked once, in Rust: every constructor hands its
parameters to hetero-analysis's `validate` (`_native.validate_analysis_params`), and
a bad one raises `pygranhet.AnalysisError` (a `ValueError` too) naming it, the same
error the computation raises on it."""

import numpy as np
import pytest

import pygranhet
from pygranhet import AnalysisError, _native, analysis
from pygranhet.analysis import (
    Consistency,
    CoupleStressSize,
    FirstPeak,
    ForceChains,
    Heterogeneity,
    PackingStructure,
    ParticleStrain,
    RegionStress,
    ShearBand,
)


def test_analysis_error_is_a_granhet_error_and_a_value_error():
    assert issubclass(AnalysisError, pygranhet.GranhetError)
    assert issubclass(AnalysisError, ValueError)
    assert pygranhet.AnalysisError is _native.AnalysisError


def test_force_chains_max_angle_of_90_is_refused_at_construction():
    """The drift of issue 14: `ForceChains(max_angle_deg=90)` passed Python's own check
    and failed in Rust; the one check is now Rust's, at construction."""
    with pytest.raises(
        AnalysisError, match=r"`max_angle_deg` is invalid: 90 must lie in \(0, 90\)"
    ):
        ForceChains(max_angle_deg=90)
    assert ForceChains(max_angle_deg=89.9).max_angle_deg == 89.9


# One bad value per parameter with a range, for every analysis class: (class, keyword
# arguments, the parameter the error names). The first two of couple stress and of
# strain passed Python's old checks and failed only in Rust.
BAD = [
    (Heterogeneity, {"n_neighbors": 2}, "n_neighbors"),
    (Heterogeneity, {"margin_diameters": -1.0}, "margin_diameters"),
    (Heterogeneity, {"margin_diameters": float("inf")}, "margin_diameters"),
    (PackingStructure, {"n_neighbors": 0}, "n_neighbors"),
    (PackingStructure, {"margin_diameters": float("nan")}, "margin_diameters"),
    (ParticleStrain, {"n_neighbors": 1}, "n_neighbors"),
    (ParticleStrain, {"degeneracy_tolerance": 0.25}, "degeneracy_tolerance"),
    (ParticleStrain, {"degeneracy_tolerance": -1e-12}, "degeneracy_tolerance"),
    (ForceChains, {"max_angle_deg": 0.0}, "max_angle_deg"),
    (ForceChains, {"max_angle_deg": 120.0}, "max_angle_deg"),
    (ForceChains, {"min_particles": 1}, "min_particles"),
    (ForceChains, {"thickness": 0.0}, "thickness"),
    (FirstPeak, {"smoothing_window": 2}, "smoothing_window"),
    (FirstPeak, {"prominence_fraction": 1.0}, "prominence_fraction"),
    (FirstPeak, {"prominence_fraction": float("nan")}, "prominence_fraction"),
    (FirstPeak, {"min_prominence": -1.0}, "min_prominence"),
    (FirstPeak, {"min_rows_before": -1}, "min_rows_before"),
    (FirstPeak, {"marker_window": 4}, "marker_window"),
    (CoupleStressSize, {"n_radii": 1}, "n_radii"),
    (CoupleStressSize, {"n_radii": 200, "n_centres": 100_000}, "n_radii"),
    (CoupleStressSize, {"n_centres": 0}, "n_centres"),
    (CoupleStressSize, {"threshold": 1.0}, "threshold"),
    (CoupleStressSize, {"thickness": -1.0}, "thickness"),
    (CoupleStressSize, {"seed": -1}, "seed"),
    (CoupleStressSize, {"centres": np.zeros((0, 2))}, "centres"),
    (CoupleStressSize, {"centres": [[0.0, np.nan]]}, "centres"),
    (ShearBand, {"k_std": -1.0}, "k_std"),
    (ShearBand, {"k_std": float("nan")}, "k_std"),
    (ShearBand, {"threshold": float("inf")}, "threshold"),
    (ShearBand, {"k_std": 2.0, "threshold": 0.1}, "k_std"),
    (Consistency, {"nx": 0}, "nx"),
    (Consistency, {"ny": 0}, "ny"),
    (Consistency, {"min_count": 0}, "min_count"),
    (RegionStress, {"thickness": 0.0}, "thickness"),
    (RegionStress, {"weighting": "areas"}, "weighting"),
]


@pytest.mark.parametrize(("cls", "kwargs", "name"), BAD, ids=lambda v: getattr(v, "__name__", v))
def test_each_bad_parameter_raises_analysis_error_naming_it(cls, kwargs, name):
    with pytest.raises(AnalysisError, match=f"^`{name}"):
        cls(**kwargs)


def test_the_band_track_takes_the_checks_of_its_parts():
    from pygranhet.analysis import BandTrack

    with pytest.raises(AnalysisError, match="^`k_std`"):
        BandTrack(k_std=-1.0)
    with pytest.raises(AnalysisError, match="^`n_neighbors`"):
        BandTrack(n_neighbors=1)


@pytest.mark.parametrize(
    ("cls", "kwargs"),
    [
        (Heterogeneity, {"n_neighbors": 2.5}),
        (Heterogeneity, {"n_neighbors": True}),
        (FirstPeak, {"min_rows_before": 2.5}),
        (ForceChains, {"max_angle_deg": "45"}),
        (RegionStress, {"weighting": 1}),
    ],
)
def test_a_parameter_of_the_wrong_type_is_a_type_error_naming_it(cls, kwargs):
    (name,) = kwargs
    with pytest.raises(TypeError, match=f"^`{name}` must be"):
        cls(**kwargs)


def test_numpy_scalars_are_taken_as_numbers():
    h = Heterogeneity(n_neighbors=np.int64(7), margin_diameters=np.float32(1.5))
    assert (h.n_neighbors, h.margin_diameters) == (7, 1.5)
    assert type(h.n_neighbors) is int


def test_validate_analysis_params_knows_every_default_and_nothing_else():
    # The defaults themselves pass, under the names `analysis_defaults` gives them.
    for name, params in analysis.DEFAULTS.items():
        _native.validate_analysis_params(name, **params)
    with pytest.raises(TypeError, match="no parameter `n_neighbour`"):
        _native.validate_analysis_params("heterogeneity", n_neighbour=6)
    with pytest.raises(ValueError, match='no analysis "heterogenity"'):
        _native.validate_analysis_params("heterogenity")
    # The mode classification has no Python class; its parameters are checked alike.
    with pytest.raises(AnalysisError, match="^`min_part_fraction`"):
        _native.validate_analysis_params("modes", min_part_fraction=1.5)
    with pytest.raises(AnalysisError, match="^`axis_exclusion_deg`"):
        _native.validate_analysis_params("modes", axis_exclusion_deg=45.0)


def _points(n=200, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 1.0, (n, 2))


# A valid contact list over `_points`: a chain 0-1-2-... with compressive forces.
def _contacts(pos):
    pairs = np.array([[i, i + 1] for i in range(len(pos) - 1)])
    points = 0.5 * (pos[pairs[:, 0]] + pos[pairs[:, 1]])
    forces = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    return {"pairs": pairs, "points": points, "forces": forces}


def _compute(obj):
    """Run `obj`'s computation on valid data (random points, a chain of contacts)."""
    pos = _points()
    box = ((-0.1, -0.1), (1.1, 1.1))
    e = np.linspace(0.0, 0.1, 101)
    if isinstance(obj, Heterogeneity):
        return obj.compute(pos, 0.01)
    if isinstance(obj, PackingStructure):
        return obj.compute(pos, 0.01, _contacts(pos), box)
    if isinstance(obj, ParticleStrain):
        return obj.compute(pos, pos * 1.01)
    if isinstance(obj, ForceChains):
        return obj.compute(pos, 0.01, _contacts(pos))
    if isinstance(obj, FirstPeak):
        return obj.compute(e, 1e5 * np.sin(40 * e) + 1e6 * e)
    if isinstance(obj, CoupleStressSize):
        return obj.compute(pos, 0.01, _contacts(pos), box)
    if isinstance(obj, ShearBand):
        return obj.compute(pos, 0.01, pos[:, 0])
    if isinstance(obj, Consistency):
        return obj.compute(pos, pos[:, 0], pos[:, 1], box)
    if isinstance(obj, RegionStress):
        return obj.compute(pos, _contacts(pos), area=1.0, radii=0.01)
    raise AssertionError(type(obj))


# A bad value of each parameter that the computation's own arguments can carry (an
# int >= 0 for the counts, a float for the rest): at construction and in the
# computation, one error.
SAME = [
    (cls, kwargs, name)
    for cls, kwargs, name in BAD
    if len(kwargs) == 1
    and name not in ("seed", "min_rows_before")
    and not isinstance(next(iter(kwargs.values())), np.ndarray | list)
]


@pytest.mark.parametrize(("cls", "kwargs", "name"), SAME, ids=lambda v: getattr(v, "__name__", v))
def test_the_error_is_the_same_at_construction_and_in_the_computation(cls, kwargs, name):
    with pytest.raises(AnalysisError) as at_construction:
        cls(**kwargs)
    obj = cls()
    _compute(obj)  # the defaults compute
    for key, value in kwargs.items():
        setattr(obj, key, value)
    with pytest.raises(AnalysisError) as in_computation:
        _compute(obj)
    assert str(in_computation.value) == str(at_construction.value)
    assert str(at_construction.value).startswith(f"`{name}")


def test_the_same_case_list_covers_every_analysis_class():
    assert {cls for cls, _, _ in SAME} == {cls for cls, _, _ in BAD}
