"""The NumPy-style docstring examples of the package run."""

import doctest
import importlib
import pkgutil

import pygranhet.analysis
import pygranhet.paper
import pygranhet.simulation
import pygranhet.specimens


def test_docstring_examples_run():
    for module in (pygranhet.simulation, pygranhet.paper, pygranhet.specimens):
        result = doctest.testmod(module, raise_on_error=False)
        assert result.attempted > 0, module.__name__
        assert result.failed == 0, module.__name__
    # The analyses, one module each: their examples together.
    attempted = 0
    for info in pkgutil.iter_modules(pygranhet.analysis.__path__):
        module = importlib.import_module(f"pygranhet.analysis.{info.name}")
        result = doctest.testmod(module, raise_on_error=False)
        assert result.failed == 0, module.__name__
        attempted += result.attempted
    assert attempted > 0
