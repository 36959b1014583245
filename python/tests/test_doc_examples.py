"""The examples in the docstrings of the cspr package run and give what they
show (doctest), module by module; a module whose optional dependency is not
installed is skipped with its reason."""

import doctest
import importlib
import pkgutil

import pytest

import cspr

MODULES = sorted(
    m.name for m in pkgutil.walk_packages(cspr.__path__, prefix="cspr.") if not m.name.endswith("_cspr")
)


@pytest.mark.parametrize("name", ["cspr", *MODULES])
def test_docstring_examples(name):
    try:
        module = importlib.import_module(name)
    except ImportError as e:
        pytest.skip(f"{name} needs {e.name}, which is not installed")
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {name} failed"
