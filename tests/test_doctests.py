"""The examples in the docstrings of simulate, tracking, compare and granimpact run, and pass.

Every docstring example of those packages is collected (``doctest``) and run
as one test, on the ``tiny`` preset (its bed settled once in the session's
private cache, tests/conftest.py) or on inputs the example builds; none is
skipped.
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("simulate", "tracking", "compare", "granimpact")
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _module_names():
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if path.name == "__main__.py":  # running it is the command line
                continue
            rel = path.relative_to(ROOT).with_suffix("")
            yield ".".join(rel.parts).removesuffix(".__init__")


def _examples():
    finder = doctest.DocTestFinder()
    out = []
    for name in _module_names():
        module = importlib.import_module(name)
        for test in finder.find(module, name):
            if test.examples:
                out.append(pytest.param(test, id=test.name))
    return out


EXAMPLES = _examples()


@pytest.mark.parametrize("test", EXAMPLES)
def test_docstring_example(test):
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    report = []
    runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)
    assert runner.tries == len(test.examples)


def test_examples_are_real():
    # at least the documented ones, and none skipped
    names = {p.values[0].name for p in EXAMPLES}
    for name in ("simulate.run.run_drop", "simulate.simulation.Simulation",
                 "compare.regimes.find_regimes", "compare.fits.fit_penetration",
                 "compare.analysis.compare_runs", "granimpact.validation"):
        assert name in names
    skipped = [f"{path.relative_to(ROOT)}:{i}"
               for package in PACKAGES for path in sorted((ROOT / package).rglob("*.py"))
               for i, line in enumerate(path.read_text().splitlines(), 1)
               if "doctest: +SKIP" in line]
    assert not skipped, f"skipped examples: {skipped}"
