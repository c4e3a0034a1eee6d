"""The examples in the docstrings of the public API run and print what they say.

The core's docstrings carry short runnable examples (``BEMTModel.solve``, ``ro.solve``,
``ro.evaluate`` and the pure functions of :mod:`rotoropt.bemt`); this runs them, so an
example that drifts from the code fails here.
"""

from __future__ import annotations

import doctest

import pytest

from rotoropt import bemt, symbolic
from rotoropt.analysis import derivatives, operating, vectorised

MODULES = [bemt, symbolic, operating, vectorised, derivatives]


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.__name__)
def test_docstring_examples_run(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{module.__name__} has no examples"
    assert result.failed == 0


def test_doctest_sees_a_wrong_example():
    # the check can fail: an example that prints the wrong number is counted as failed
    def wrong():
        """
        >>> 1 + 1
        3
        """

    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(verbose=False)
    for test in finder.find(wrong, "wrong", globs={}):
        runner.run(test, out=lambda s: None)
    assert runner.failures == 1
