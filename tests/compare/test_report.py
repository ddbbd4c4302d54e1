"""The HTML report: self-contained, the headline against the paper, reasons for fits not made."""

from __future__ import annotations

import base64
import re

from compare.report import write_report


def test_report_with_experiment_and_simulation(sim_runs, exp_trajs, tmp_path):
    page = write_report(exp_trajs, sim=sim_runs[1:4], out=tmp_path / "r", force_laws=True,
                        progress=False)
    html = page.read_text()
    imgs = re.findall(r'<img alt="(fig\d)" src="data:image/png;base64,([^"]+)"', html)
    assert [n for n, _ in imgs] == ["fig1", "fig2", "fig3", "fig4", "fig5"]
    for _, data in imgs:
        assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
    assert not re.search(r'(src|href)="(?!data:)', html)  # nothing outside the page
    assert "0.0064 &plusmn; 0.0001" in html and "2.1 &plusmn; 0.2" in html
    assert "0.047 &plusmn; 0.004" in html and "0.57" in html
    assert "Katsuragi" in html and "&Delta;AIC" in html
    # Every fit is listed with its window: the penetration window in s, the band in Hz.
    assert html.count("0.02&ndash;0.15 s") >= 5
    assert "Hz" in html


def test_report_shows_reasons(exp_trajs, tmp_path):
    page = write_report(exp_trajs[:1], out=tmp_path / "r", force_laws=False, progress=False)
    html = page.read_text()
    assert "fig1 not drawn: no simulation run with snapshots" in html
    assert "no force distributions" in html or "no simulation run folder" in html
    # One run: alpha still fits through the origin, but there is no depth slope.
    assert "needs at least 2 runs" in html
