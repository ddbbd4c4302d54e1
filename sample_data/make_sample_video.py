"""Recreate sample_data/drop_v238.avi: synthetic footage of one drop, with a known path.

Rendered by :func:`tracking.artificial.render_drop` (deterministic: fixed seed).
A 4.46 cm dark disk falls freely for 0.05 s and hits a bed of black and grey
grains at v0 = 2.38 m/s (t = 0 at frame 50.3), then decelerates at the paper's
a = alpha v0 g = 0.0064 s/cm * 238 cm/s * 9.81 m/s^2 = 14.94 m/s^2 and stops
after 0.159 s, 18.96 cm deep. 640 x 480 px at 12 px/cm (the disk is 53.5 px
across), recorded at 1000 fps (the container says 30 fps, as a high-speed
camera's file would), 235 frames, half-frame exposure (motion blur), light
noise, flicker and vignetting, MPEG-4 part 2 (mp4v) compression.

Run from the repository root::

    .venv/bin/python sample_data/make_sample_video.py
"""

from pathlib import Path

from tracking.artificial import DropScene, render_drop, write_video

SCENE = DropScene(
    width_px=640, height_px=480, px_per_cm=12.0, fps=1000.0, v0_m_s=2.38,
    alpha_s_cm=0.0064, g_m_s2=9.81, diameter_m=0.0446, t_first_s=-0.0503, n_frames=235,
    surface_y_px=180.0, x_px=320.37, projectile="dark", exposure=0.5, n_sub=2, noise=0.8,
    flicker=0.005, vignetting=0.1, jpeg_quality=None, seed=238,
)
"""The sample's true parameters."""

PATH = Path(__file__).with_name("drop_v238.avi")


def main():
    frames, truth = render_drop(SCENE)
    write_video(frames, PATH, fps=30.0, codec="mp4v")
    a = truth.attrs
    print(f"wrote {PATH} ({PATH.stat().st_size / 1e6:.2f} MB): {len(frames)} frames, "
          f"surface at row {a['surface_y_px']:.3f}, impact at frame {a['impact_frame']:.2f}, "
          f"radius {a['radius_px']:.2f} px, v0 {a['v0_m_s']} m/s")


if __name__ == "__main__":
    main()
