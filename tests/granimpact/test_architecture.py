"""The import rules, checked by walking every module's imports (its syntax tree).

- ``tracking`` and ``simulate`` never import each other, nor ``compare``;
- ``compare`` imports neither producer;
- all three may import, from ``granimpact``, only its neutral modules: the
  formats, the constants, the errors, the validators, the disk drawing and
  the kinematics (free-fall fit, derivatives),
  (nothing of the application layer: the command line, the pipeline, sweeps);
- the neutral modules import none of the three packages and nothing of the
  application layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("tracking", "simulate", "compare")
NEUTRAL = ("granimpact", "granimpact.formats", "granimpact.constants", "granimpact.errors",
           "granimpact.validation", "granimpact.drawing", "granimpact.kinematics")


def _modules(package: str):
    for path in sorted((ROOT / package).rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        name = ".".join(rel.parts).removesuffix(".__init__")
        yield name, path


def _imports(path: Path) -> set[str]:
    """Every module ``path`` imports, anywhere in it (function-local imports too)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
    return out


def _ours(name: str) -> str | None:
    top = name.split(".")[0]
    return top if top in (*PACKAGES, "granimpact") else None


def _is_neutral(name: str) -> bool:
    return any(name == n or name.startswith(n + ".") for n in NEUTRAL[1:]) or name in (
        "granimpact", "granimpact.__version__", "granimpact.errors.InputError")


def _neutral_module(name: str) -> bool:
    return any(name == n or name.startswith(n + ".") for n in NEUTRAL[1:])


@pytest.mark.parametrize("package", PACKAGES)
def test_packages_import_only_themselves_and_the_neutral_home(package):
    bad = []
    for name, path in _modules(package):
        for imp in _imports(path):
            top = _ours(imp)
            if top is None or top == package:
                continue
            if top == "granimpact" and _is_neutral(imp):
                continue
            bad.append(f"{name} imports {imp}")
    assert not bad, "; ".join(bad)


def test_neutral_home_imports_no_package_and_no_application():
    bad = []
    for name, path in _modules("granimpact"):
        if not _neutral_module(name) and name != "granimpact":
            continue
        for imp in _imports(path):
            top = _ours(imp)
            if top in PACKAGES or (top == "granimpact" and not _is_neutral(imp)):
                bad.append(f"{name} imports {imp}")
    assert not bad, "; ".join(bad)


def test_the_walk_sees_what_it_should():
    # the rules above can fail: the application layer does import the producers
    seen = set()
    for _, path in _modules("granimpact"):
        seen |= {_ours(i) for i in _imports(path)}
    assert {"tracking", "simulate", "compare"} <= seen
    assert any(n == "granimpact.formats" for n, _ in _modules("granimpact"))
