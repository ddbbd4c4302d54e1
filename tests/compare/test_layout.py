"""Every figure reads at the size the report shows it: no text overlaps, nothing under 8 pt.

matplotlib's own layout machinery measures each drawn text and panel
(window extents in pixels); :func:`compare.figures.layout_overlaps` lists
every text that overlaps another text or a panel it does not belong to, and
every font below 8 pt. The PNG must be narrow enough to be shown unscaled
in the report's column, so that 8 pt there is 8 pt on the page.
"""

from __future__ import annotations

import matplotlib
import pytest
from matplotlib.figure import Figure as MplFigure

from compare import figures as figs

FIGURES = ("fig1", "fig2", "fig3", "fig4", "fig5")


@pytest.mark.parametrize("name", FIGURES)
def test_no_overlap_and_readable_fonts(comparison, name):
    comp, _ = comparison
    fig = comp.figures[name]
    assert fig.ok, fig.reason
    with matplotlib.rc_context(figs.STYLE):
        problems = figs.layout_overlaps(fig.figure)
    assert problems == []


@pytest.mark.parametrize("name", FIGURES)
def test_shown_unscaled_in_the_report(comparison, name):
    from PIL import Image

    comp, _ = comparison
    with Image.open(comp.figures[name].png) as im:
        width = im.size[0]
    assert width <= 62 * 16  # the report's column is 62rem of 16 px


def test_the_check_finds_what_it_should():
    # a label under an inset, labels overprinted, a tiny font: all caught
    fig = MplFigure(figsize=(4, 3))
    ax = fig.subplots()
    ax.text(0.2, 0.8, "a label under an inset", transform=ax.transAxes)
    ins = ax.inset_axes([0.1, 0.7, 0.8, 0.25])
    ins.plot([0, 1], [0, 1])
    ax.text(0.5, 0.5, "one", transform=ax.transAxes)
    ax.text(0.5, 0.5, "two", transform=ax.transAxes)
    ax.set_xlabel("small", fontsize=5)
    problems = figs.layout_overlaps(fig)
    text = " | ".join(problems)
    assert "'a label under an inset' overlaps the panel" in text
    assert "'one' overlaps 'two'" in text
    assert "'small' is 5 pt" in text


def test_importing_changes_no_backend():
    import subprocess
    import sys

    code = ("import matplotlib; b = matplotlib.get_backend(); import compare.figures; "
            "print(b == matplotlib.get_backend() and 'matplotlib.pyplot' not in __import__('sys')"
            ".modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={"MPLBACKEND": "svg", "PATH": ""}, check=True).stdout.strip()
    assert out == "True"
