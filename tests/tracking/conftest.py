"""Shared synthetic footage for the tracking tests (rendered once per session).

The tests also share small helpers (``_camera_files``) from this folder.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from tracking.artificial import DropScene, render_drop

sys.path.insert(0, str(Path(__file__).resolve().parent))

# A short drop on a small frame: 10 px/cm (the disk is 44.6 px across), 1000 fps,
# 30 ms of free fall (the disk enters through the top edge), 80 ms of penetration.
SMALL = DropScene(
    width_px=200, height_px=290, px_per_cm=10.0, fps=1000.0, t_first_s=-0.0373, n_frames=118,
    surface_y_px=118.0, x_px=100.4, seed=5,
)


@pytest.fixture(scope="session")
def grains_dark():
    return render_drop(SMALL)


@pytest.fixture(scope="session")
def grains_bright():
    return render_drop(SMALL, projectile="bright", seed=6)


@pytest.fixture(scope="session")
def defects():
    return render_drop(SMALL, seed=7, exposure=1.0, n_sub=4, noise=5.0, flicker=0.02,
                       vignetting=0.15, jpeg_quality=70)


@pytest.fixture(scope="session")
def small():
    """The short drop scene the footage fixtures render."""
    return SMALL


@pytest.fixture(scope="session")
def centre_rms():
    return _centre_rms


def _centre_rms(data, truth):
    """RMS of the centre's distance from the truth over the frames found, px."""
    d = data.set_index("frame")
    t = truth.set_index("frame").loc[d.index]
    e2 = (d["x_px"] - t["x_px"]) ** 2 + (d["y_px"] - t["y_px"]) ** 2
    return float(np.sqrt(np.nanmean(e2[d["found"]])))
