"""The LAMMPS cross-check tier: find (or install) LAMMPS once per session.

LAMMPS runs from its own environment, ``.lammps-venv`` at the repository
root, created on first use with ``pip install "lammps[mpi]"`` (or from
``$GRANIMPACT_LAMMPS_PYTHON``). When it cannot be had (no network, a failed
install, a broken MPI library), every test of the tier is SKIPPED with the
reason, never passed. ``GRANIMPACT_NO_INSTALL=1`` forbids the install.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _harness  # noqa: E402

_FOUND = {}


def _lammps():
    if not _FOUND:
        _FOUND["python"], _FOUND["reason"] = _harness.find_lammps()
    return _FOUND["python"], _FOUND["reason"]


@pytest.fixture(scope="session")
def lammps_python():
    """Path of the Python that runs LAMMPS; skips the test when unavailable."""
    python, reason = _lammps()
    if python is None:
        pytest.skip(f"LAMMPS unavailable: {reason}")
    return python


def _fmt(v):
    if v is None:
        return ""
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def pytest_terminal_summary(terminalreporter):
    if _harness.SUMMARY:
        tr = terminalreporter
        tr.section("LAMMPS cross-check: measured agreement")
        tr.write_line(f"{'case':44s} {'quantity':28s} {'LAMMPS':>14s} {'simulator':>14s}")
        for case, q, a, b, _ in _harness.SUMMARY:
            a = float(a) if a is not None and not isinstance(a, int) else a
            b = float(b) if b is not None and not isinstance(b, int) else b
            tr.write_line(f"{case:44s} {q:28s} {_fmt(a):>14s} {_fmt(b):>14s}")
    if _FOUND and _FOUND["python"] is None:
        terminalreporter.write_line(
            f"crosscheck: LAMMPS unavailable, the cross-check tier was SKIPPED: "
            f"{_FOUND['reason']}", red=True)
