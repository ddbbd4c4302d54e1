"""The paper's numbers live in granimpact.constants only: simulate and compare never retype them.

Every module of ``simulate/`` and ``compare/`` is parsed and each numeric
literal in its code (not its docstrings or comments: prose may quote the
paper) is held against the constants of :mod:`granimpact.constants`, in the
units the constants use and in the few others the code has used (cm, g,
radii, s/m). A literal that equals one is a retyped paper value; a literal
tuple or list equal to one of the constants' tuples (a window, the snapshot
times, a value with its error) is one too. Values too common to tell apart
from any other use (0.02, 0.1, 1e-6 ...) are looked for only as tuples.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest

from granimpact import constants as C

ROOT = Path(__file__).resolve().parents[2]

#: Numbers of the constants that code also needs for other things (a tolerance of
#: 0.02, a 10 kHz rate, a 1e-6 relative tolerance, a factor 3): not searched alone.
COMMON = {0.0001, 0.004, 0.02, 0.05, 0.1, 0.12, 0.15, 0.2, 0.3, 1.5, 3.0, 1e-6, 1e-5, 1e4}


def _constants():
    scalars, tuples = {}, {}
    for name, value in vars(C).items():
        if not name.isupper():
            continue
        if isinstance(value, tuple):
            tuples[value] = name
            for i, v in enumerate(value):
                scalars.setdefault(v, f"{name}[{i}]")
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            scalars.setdefault(value, name)
    tuples[(C.IMPACT_END_S, C.COLLAPSE_S)] = "(IMPACT_END_S, COLLAPSE_S)"
    # the same numbers in the other units the code has used
    derived = {
        C.ALPHA_S_PER_CM[0] * 100: "ALPHA_S_PER_CM in s/m",
        C.FSTAR_SLOPE_MN_S_PER_CM[0] / 10: "FSTAR_SLOPE_MN_S_PER_CM in N s/m",
        C.PROJECTILE_DIAMETER_M / 2: "the projectile's radius",
        C.PROJECTILE_DIAMETER_M * 100: "PROJECTILE_DIAMETER_M in cm",
        C.PROJECTILE_MASS_KG * 1e3: "PROJECTILE_MASS_KG in g",
        C.D_SMALL_M / 2: "the small grain's radius", C.D_LARGE_M / 2: "the large grain's radius",
        C.D_SMALL_M * 100: "D_SMALL_M in cm", C.D_LARGE_M * 100: "D_LARGE_M in cm",
        C.M_SMALL_KG * 1e3: "M_SMALL_KG in g", C.M_LARGE_KG * 1e3: "M_LARGE_KG in g",
    }
    scalars.update({v: n for v, n in derived.items() if v not in scalars})
    return {v: n for v, n in scalars.items() if v not in COMMON}, tuples


SCALARS, TUPLES = _constants()


def _number(node):
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
            and not isinstance(node.value, bool):
        return node.value
    return None


def _same(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)


def paper_literals(source: str) -> list[str]:
    """Every retyped paper value in ``source``: ``"line N: 9.81 (G_M_S2)"``."""
    found = []
    tree = ast.parse(source)
    every = [v for v in vars(C).values() if isinstance(v, (int, float))
             and not isinstance(v, bool)]
    for node in tree.body:  # a module constant set to a paper value: a second home for it
        if isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None:
            value = _number(node.value)
            if value is not None and any(_same(value, v) for v in every):
                found.append(f"line {node.lineno}: module constant = {value!r}")
    for node in ast.walk(tree):
        if isinstance(node, (ast.Tuple, ast.List)) and node.elts:
            values = [_number(e) for e in node.elts]
            if None not in values:
                for value, name in TUPLES.items():
                    if len(value) == len(values) and all(map(_same, value, values)):
                        found.append(f"line {node.lineno}: {tuple(values)} ({name})")
        value = _number(node)
        if value is not None:
            for paper, name in SCALARS.items():
                if _same(value, paper):
                    found.append(f"line {node.lineno}: {value!r} ({name})")
    return found


def _sources():
    return list(_each_source())


def _each_source():
    for package in ("simulate", "compare"):
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            yield pytest.param(path, id=rel)


@pytest.mark.parametrize("path", _sources())
def test_no_paper_value_is_retyped(path):
    found = paper_literals(path.read_text())
    assert not found, (f"{path.relative_to(ROOT)} retypes the paper's numbers; take them from "
                       "granimpact.constants: " + "; ".join(found))


def test_the_search_finds_retyped_values_and_only_those():
    planted = '''
"""A docstring may say g = 9.81 m/s^2 and quote the window 0.100-0.108 s."""
g = 9.81  # a comment may too: 9.81
d1 = 0.456e-2
window = (0.100, 0.108)
times = [0.02, 0.05, 0.12, 0.2]
pen = (0.02, 0.15)
PAPER_IMPACT_END_S = 0.02
k = 3.2e3
mass = 32.2e-3
radius = 0.0223
alpha = 0.64
def f(v0=2.38, n=12600):
    return -4.46e-2
'''
    found = paper_literals(planted)
    lines = sorted({int(f.split(":")[0].split()[1]) for f in found})
    assert lines == [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14]
    assert any("(0.1, 0.108) (FORCE_WINDOW_S)" in f for f in found)
    assert any("G_M_S2" in f for f in found)
    clean = '''
from granimpact import constants as C
g = C.G_M_S2
window = C.FORCE_WINDOW_S
_MIN_POINTS = 8
def f(tol=0.02, rate_hz=1e4):
    return (0.0, 0.02)
'''
    assert paper_literals(clean) == []
