"""Errors in Python's terms (issue 17): a wrong argument names the Python argument and
says what to pass, instead of a scene key or a raw Python error."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pygranhet
from pygranhet.analysis import ForceChains, Heterogeneity, PackingStructure

POS = [[0.0, 0.0], [0.02, 0.0]]
RAD = [0.005, 0.005]


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"friction": -1.0}, pygranhet.SceneError, "`friction` = -1"),
        ({"local_damping": 1.5}, pygranhet.SceneError, "`local_damping` = 1.5"),
        ({"kn": -1.0}, pygranhet.SceneError, "`kn` = -1"),
        ({"dt_factor": 2.0}, pygranhet.SceneError, "`dt_factor` = 2"),
        ({"gravity": -9.81}, TypeError, r"`gravity` must be a pair \(x, y\)"),
        ({"gravity": (0.0, "down")}, TypeError, "`gravity` must be a pair"),
        ({"gravity": (0.0, float("nan"))}, ValueError, "`gravity` must be finite"),
        ({"walls": [(0, 0, 0, 1)]}, TypeError, r"`walls\[0\]` must be \(\(x, y\), \(nx, ny\)\)"),
        ({"walls": [((0, 0), (0, 0))]}, ValueError, r"`walls\[0\]` has a zero normal"),
        ({"walls": 3}, TypeError, "`walls` must be a sequence"),
        ({"periodic_x": (0, 0, 0.6)}, TypeError, r"`periodic_x` must be an interval \(lo, hi\)"),
        ({"periodic_x": (0.6, 0.0)}, ValueError, "`periodic_x` = .* must have lo < hi"),
    ],
)
def test_a_bad_simulation_argument_names_itself(kwargs, error, message) -> None:
    with pytest.raises(error, match=message):
        pygranhet.Simulation(POS, RAD, **kwargs)


def test_the_scene_keys_no_longer_leak_into_simulation_errors() -> None:
    with pytest.raises(pygranhet.SceneError) as e:
        pygranhet.Simulation(POS, RAD, friction=-1.0)
    assert "material." not in str(e.value)


def test_contacts_that_are_not_a_mapping_say_what_to_pass() -> None:
    pos = np.array(POS)
    with pytest.raises(TypeError, match="`contacts` must be a mapping of contact arrays"):
        ForceChains().compute(pos, RAD, [])


@pytest.mark.parametrize(
    ("box", "error", "message"),
    [
        ((0, 0, 0.6, 0.6), TypeError, r"`box` must be \(\(xmin, ymin\), \(xmax, ymax\)\)"),
        (((0, 0), (0, 0.6)), ValueError, "max > min"),
        (((0, 0), (0.6, "a")), TypeError, r"`box\[1\]` must be a pair"),
    ],
)
def test_a_malformed_box_says_its_shape(box, error, message) -> None:
    rng = np.random.default_rng(0)
    pos = rng.uniform(0.0, 0.5, (200, 2))
    with pytest.raises(error, match=message):
        Heterogeneity().compute(pos, 0.005, box=box)


def test_a_box_that_leaves_the_particles_outside_is_refused() -> None:
    # 2,000 particles in a 1 m square against a box of 0.1 m (a box in other units, or
    # of another snapshot): the analysis would silently keep 20 of them.
    rng = np.random.default_rng(1)
    pos = rng.uniform(0.0, 1.0, (2000, 2))
    with pytest.raises(ValueError, match=r"leaves \d+ of 2000 particle centres outside"):
        Heterogeneity().compute(pos, 0.003, box=((0.0, 0.0), (0.1, 0.1)))
    contacts = {
        "pairs": np.zeros((0, 2), int),
        "points": np.zeros((0, 2)),
        "forces": np.zeros((0, 2)),
    }
    with pytest.raises(ValueError, match="particle centres outside"):
        PackingStructure().compute(pos, 0.003, contacts, box=((0.0, 0.0), (0.1, 0.1)))
    # The box of the walls is accepted.
    Heterogeneity().compute(pos, 0.003, box=((0.0, 0.0), (1.0, 1.0)))


def test_a_confining_stress_meant_in_kpa_is_warned_of(tmp_path) -> None:
    out = tmp_path / "soft.h5"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # A valid test a thousand times softer than meant: it runs, with a warning.
        pygranhet.biaxial(
            out,
            overrides={
                "test.confining_stress": 300.0,
                "specimen.width": 0.05,
                "specimen.height": 0.075,
                "test.final_strain": 0.002,
            },
            progress=False,
        )
    msgs = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert any("test.confining_stress = 300 Pa is below 1 kPa" in m for m in msgs), msgs
    assert out.exists()
