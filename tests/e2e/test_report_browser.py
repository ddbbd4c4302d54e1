"""The report page in a real browser: headless Chromium loads it, every image decodes, no
script error, and a screenshot is taken.

Needs Debian's ``chromium`` (``.ci/run`` installs it); skips with that reason otherwise.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from compare._synthetic import write_synthetic_run, write_synthetic_trajectory
from compare.report import _SCRIPT_HEAD, _SCRIPT_TAIL, write_report

_GIF = ("data:image/gif;base64,"
        "R0lGODlhAQABAIAAAP///wAAACH5BAEAAAAALAAAAAABAAEAAAICRAEAOw==")  # a 1x1 image
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium is not installed (apt-get install chromium)")


def _chromium(tmp_path, *args, timeout=90):
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--no-first-run", "--disable-extensions", "--mute-audio",
           f"--user-data-dir={tmp_path / 'chromium-profile'}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


def _status(tmp_path, page):
    res = _chromium(tmp_path, "--virtual-time-budget=10000", "--dump-dom", page.as_uri())
    m = re.search(r'<div id="page-status"[^>]*>', res.stdout)
    assert m, f"no page status in the DOM (chromium rc {res.returncode}): {res.stderr[-500:]}"
    tag = m.group(0)
    return {k: v for k, v in re.findall(r'data-([a-z]+)="([^"]*)"', tag)}


def test_checker_catches_broken_image_and_script_error(tmp_path):
    page = tmp_path / "broken.html"
    page.write_text(f"""<!DOCTYPE html><html><head>{_SCRIPT_HEAD}</head><body>
<div id="page-status" hidden></div><img alt="good" src="{_GIF}">
<img alt="missing" src="data:image/png;base64,AAAA"><script>undefinedFunction();</script>
{_SCRIPT_TAIL}</body></html>""")
    st = _status(tmp_path, page)
    assert st.get("loaded") == "yes"
    assert st["broken"] == "missing"
    assert "undefinedFunction" in st["errors"]


def test_report_renders_in_chromium(tmp_path):
    sims = [write_synthetic_run(tmp_path / f"sim{i}", v, seed=i, fluct_beta=2.1,
                                fluct_rms_m_s2=1.0, n_in=300)
            for i, v in enumerate((1.12, 2.38, 3.0))]
    exp = write_synthetic_trajectory(tmp_path / "drop", 2.38, rate_hz=2000, noise_y_m=2e-5,
                                     source="tracking", seed=7)
    page = write_report([exp], sim=sims, out=tmp_path / "report", force_laws=False,
                        progress=False)
    st = _status(tmp_path, page)
    assert st.get("loaded") == "yes", st
    assert st["images"] == "5"
    assert st["broken"] == "", f"images that did not decode: {st['broken']}"
    assert st["errors"] == "", f"script errors: {st['errors']}"

    shot = tmp_path / "report.png"
    res = _chromium(tmp_path, f"--screenshot={shot}", "--window-size=1280,2400",
                    "--hide-scrollbars", page.as_uri())
    assert shot.exists(), res.stderr[-500:]
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)
    assert img.shape[0] == 2400 and img.shape[1] == 1280
    assert img[..., :3].std() > 0.05  # not a blank page
