"""tracking: the projectile's trajectory y(t) from high-speed footage.

Footage (AVI, MP4, MOV, or folders of numbered TIFF/PNG frames) is decoded in
order with OpenCV; in each frame the projectile is found by template matching
in a window predicted from the previous frames and its centre refined to a
fraction of a pixel with trackpy's centre of mass on a coverage map. The
scale comes from the projectile's known diameter, the initial bed surface from
the first frame; a free-fall fit before impact gives the impact time, v0 and
a check on g. The result is a trajectory in the schema of
:mod:`granimpact.formats` (``y_m``: depth of the projectile's bottom below the
initial surface, down positive, ``t_s = 0`` at impact), as in Pica Ciamarra
et al., PRL 92, 194301 (2004).

Example
-------
>>> import tracking
>>> r = tracking.track_video("sample_data/drop_v238.avi", fps=1000)  # doctest: +SKIP
>>> r.trajectory.data[["t_s", "y_m", "v_m_s"]].head()                 # doctest: +SKIP
"""

from tracking.artificial import DropScene, render_drop, write_frame_folder, write_video
from tracking.calibrate import Scale, Surface, find_surface, scale_from_radii
from tracking.detect import Blob, disk_template, find_blob, match_disk
from tracking.frames import FrameSource, TrackingWarning, open_frames
from tracking.kinematics import FreeFall, default_savgol_window, fit_free_fall, savgol_derivatives
from tracking.overlay import write_overlay
from tracking.refine import Refined, coverage_map, refine_disk
from tracking.track import (
    DIAMETER_M,
    FLAGS,
    TrackOptions,
    TrackResult,
    track_frames,
    track_video,
    track_videos,
    write_result,
)

__all__ = [
    "DIAMETER_M",
    "FLAGS",
    "Blob",
    "DropScene",
    "FrameSource",
    "FreeFall",
    "Refined",
    "Scale",
    "Surface",
    "TrackOptions",
    "TrackResult",
    "TrackingWarning",
    "coverage_map",
    "default_savgol_window",
    "disk_template",
    "find_blob",
    "find_surface",
    "fit_free_fall",
    "match_disk",
    "open_frames",
    "refine_disk",
    "render_drop",
    "savgol_derivatives",
    "scale_from_radii",
    "track_frames",
    "track_video",
    "track_videos",
    "write_frame_folder",
    "write_overlay",
    "write_result",
    "write_video",
]
