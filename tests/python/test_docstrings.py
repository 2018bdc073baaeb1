"""The NumPy-style docstring examples of the package run."""

import doctest

import pygranhet.simulation


def test_docstring_examples_run():
    result = doctest.testmod(pygranhet.simulation, raise_on_error=False)
    assert result.attempted > 0
    assert result.failed == 0
