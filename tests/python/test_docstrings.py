"""The NumPy-style docstring examples of the package run."""

import doctest

import pygranhet.analysis
import pygranhet.paper
import pygranhet.simulation
import pygranhet.specimens


def test_docstring_examples_run():
    for module in (
        pygranhet.simulation,
        pygranhet.analysis,
        pygranhet.paper,
        pygranhet.specimens,
    ):
        result = doctest.testmod(module, raise_on_error=False)
        assert result.attempted > 0, module.__name__
        assert result.failed == 0, module.__name__
