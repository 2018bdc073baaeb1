"""The NumPy-style docstring examples of the package run."""

import doctest
import importlib
import pkgutil

import pygranhet.analysis
import pygranhet.paper
import pygranhet.simulation
import pygranhet.specimens


def test_docstring_examples_run():
    for module in (pygranhet.simulation, pygranhet.specimens):
        result = doctest.testmod(module, raise_on_error=False)
        assert result.attempted > 0, module.__name__
        assert result.failed == 0, module.__name__
    # The packages, a module per part: their examples together.
    for package in (pygranhet.analysis, pygranhet.paper):
        attempted = 0
        for info in pkgutil.iter_modules(package.__path__):
            module = importlib.import_module(f"{package.__name__}.{info.name}")
            result = doctest.testmod(module, raise_on_error=False)
            assert result.failed == 0, module.__name__
            attempted += result.attempted
        assert attempted > 0, package.__name__
