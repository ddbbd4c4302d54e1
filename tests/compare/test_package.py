"""The package's surface: light to import, every public name resolves."""

from __future__ import annotations

import subprocess
import sys

import compare


def test_import_is_light():
    code = ("import sys, compare, granimpact.formats; "
            "heavy = [m for m in sys.modules if m.split('.')[0] in ('scipy', 'matplotlib')]; "
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == ""


def test_public_names_resolve():
    for name in compare.__all__:
        assert getattr(compare, name) is not None, name
    assert "fit_alpha" in dir(compare)
