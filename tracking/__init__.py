"""tracking: the projectile's trajectory y(t) from high-speed footage.

Footage (the cameras' own Photron MRAW and Phantom CINE files, which hold the
recording rate and 12-bit frames; AVI, MP4, MOV; folders or stacks of 8- or
16-bit TIFF/PNG frames) is read in order; in each frame the projectile is
found by its appearance, learned from the free-fall frames, in a window
predicted from the previous frames, and its centre refined to a fraction of a
pixel with trackpy's centre of mass on a coverage map. The scale comes from
the projectile's known diameter, the initial bed surface (row, tilt) from the
first frame's texture, gravity's direction in the image from the free fall;
a free-fall fit before impact gives the impact time, v0 and a check on g.
Every trajectory passes consistency checks before it is written. The result
is a trajectory in the schema of :mod:`granimpact.formats` (``y_m``: depth
of the projectile's bottom below the initial surface along gravity, down
positive, ``t_s = 0`` at impact), as in Pica Ciamarra et al., PRL 92, 194301
(2004).

Examples
--------
>>> import tracking
>>> r = tracking.track_video("sample_data/drop_v238.avi", tracking.TrackOptions(fps=1000))
>>> r.trajectory.data[["t_s", "y_m", "v_m_s"]].shape[1]
3
"""

from tracking.artificial import (
    DropScene,
    random_scene,
    render_drop,
    write_frame_folder,
    write_video,
)
from tracking.batch import track_videos
from tracking.calibrate import Scale, Surface, find_surface, scale_from_radii
from tracking.detect import Appearance, Blob, disk_template, find_blob, match_disk, radius_at
from tracking.frames import FrameSource, TrackingWarning, open_frames
from tracking.kinematics import (
    FreeFall,
    Gravity,
    default_savgol_window,
    fit_free_fall,
    gravity_angle,
    savgol_derivatives,
)
from tracking.options import TrackOptions
from tracking.overlay import write_failing_frames, write_overlay
from tracking.refine import Refined, coverage_map, refine_disk
from tracking.result import FLAGS, TrackResult, write_result
from tracking.track import track_frames, track_video

__all__ = [
    "FLAGS",
    "Appearance",
    "Blob",
    "DropScene",
    "FrameSource",
    "FreeFall",
    "Gravity",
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
    "gravity_angle",
    "match_disk",
    "open_frames",
    "radius_at",
    "random_scene",
    "refine_disk",
    "render_drop",
    "savgol_derivatives",
    "scale_from_radii",
    "track_frames",
    "track_video",
    "track_videos",
    "write_failing_frames",
    "write_frame_folder",
    "write_overlay",
    "write_result",
    "write_video",
]
