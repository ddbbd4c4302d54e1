"""The README runs as written: every shell and Python block in it, in order.

The blocks run in a fresh folder that looks like a clone's root to them
(``sample_data`` and ``.venv`` linked in), the shell blocks in one ``bash``
session from a PATH without the toolkit (so the README's own activation line
must work), then the Python blocks in one interpreter. Two things are not
run as written:

- ``make`` lines are checked, not run: ``make -n TARGET`` must succeed in the
  repository (``make test`` would run this very suite, ``make demo`` takes
  two minutes and runs in CI as the demo);
- :data:`PAPER_TO_TINY`, the one substitution: the README's paper-size
  simulations (``--preset paper``, ``preset="paper"``) run on the 300-grain
  ``tiny`` bed, so the whole README runs in about a minute.

A block that fails fails this test with its output.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"

PAPER_TO_TINY = {"--preset paper": "--preset tiny", 'preset="paper"': 'preset="tiny"'}
"""The one substitution: the paper's 15,000-grain bed becomes the 300-grain test bed."""

_FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def blocks(text: str) -> list[tuple[str, str]]:
    """The fenced blocks of a Markdown text as (language, code), in order."""
    return [(m.group(1), m.group(2)) for m in _FENCE.finditer(text)]


def _substituted(code: str) -> str:
    for a, b in PAPER_TO_TINY.items():
        code = code.replace(a, b)
    return code


def _shell_script(codes: list[str]) -> str:
    lines = ["set -euo pipefail"]
    for code in codes:
        for line in _substituted(code).splitlines():
            stripped = line.split("#", 1)[0].strip()
            if stripped.startswith("make "):
                target = stripped.split()[1]
                line = f"make -n -C {ROOT} {target} > /dev/null"
            lines.append(line)
    return "\n".join(lines) + "\n"


def test_the_readme_has_what_this_test_runs():
    found = blocks(README.read_text())
    langs = [lang for lang, _ in found]
    assert langs.count("sh") >= 3 and langs.count("python") >= 1
    text = "".join(code for _, code in found)
    assert "make demo" in text and "make test" in text
    assert "source .venv/bin/activate" in text  # how to get granimpact on the PATH
    assert any(k in text for k in PAPER_TO_TINY)  # the substitution has something to do


@pytest.mark.slow
def test_every_block_runs(tmp_path):
    found = blocks(README.read_text())
    shell = [code for lang, code in found if lang in ("sh", "bash")]
    python = [code for lang, code in found if lang == "python"]
    (tmp_path / "sample_data").symlink_to(ROOT / "sample_data")
    (tmp_path / ".venv").symlink_to(Path(sys.prefix))
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    venv_bin = str(Path(sys.prefix) / "bin")
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if p and Path(p) != Path(venv_bin))
    script = tmp_path / "readme.sh"
    script.write_text(_shell_script(shell))
    done = subprocess.run(["bash", str(script)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=900)
    assert done.returncode == 0, f"README shell blocks failed:\n{done.stdout}\n{done.stderr}"
    assert "Traceback" not in done.stderr
    for name in ("tracked/drop_v238.csv", "report/index.html", "fits/summary.json", "drop.png",
                 "v238.avi", "runs/v238/trajectory.json"):
        assert (tmp_path / name).exists(), name
    code = tmp_path / "readme.py"
    code.write_text("\n\n".join(_substituted(c) for c in python))
    done = subprocess.run([sys.executable, str(code)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, f"README Python blocks failed:\n{done.stdout}\n{done.stderr}"
    assert "tracking" in done.stdout and "simulation" in done.stdout  # alpha of each source
    assert (tmp_path / "fits-py" / "summary.json").exists()
