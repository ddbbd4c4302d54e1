"""From the positions of the pass to a trajectory, and the checks it must pass.

Once every frame is read: the scale (:mod:`tracking.calibrate`), gravity's
direction in the image and the free fall, impact and v0
(:mod:`tracking.kinematics`), the depth along gravity, and the consistency
checks that decide whether the trajectory may be written:

- what was followed falls above the bed (found first clear of the surface, not
  rising before it reaches it): otherwise it is a grain the impact threw up, or
  the projectile already in the bed, and the run stops and says so;
- the free fall's g is 9.81 m/s^2 (a wrong sign, or a value a wrong
  recording rate explains, stops the run and says which rate gives 9.81);
  once it is, v0 and the impact come from the free fall fitted again with
  g known (two parameters), which a short fall needs;
- the apparent diameter is constant (frames whose disk is more than 8% off
  are flagged ``diameter``);
- the path is continuous (a frame more than max(1 px, 6 robust sigma) off a
  local parabola through its neighbours, or farther from the previous frame
  than the motion allows, or, after impact, found after a gap farther from the
  last trusted frame than its speed there carries it, is flagged ``jump``);
- the projectile is followed to the end (frames where it is in view but not
  found are counted), and placed in the frames before the first detection
  whose centre the free fall's path puts in view (else a warning);
- the centre is precise among the grains: its scatter about a local
  parabola after impact is below 0.08 px (else a warning; a bias that does not
  scatter is not seen by this check), and the disk's area radius there is
  within 0.075 px of the free fall's (else a warning: coverage gained or lost on
  one side of the edge, a steady bias of the centre of up to twice as much);
- the centre rests on enough of the edge among the grains: at most 10% of the
  frames after impact have under a fifth of the edge measured (else a
  warning: such a centre rests on a few directions, whose errors it takes
  whole, and it can be off by a few tenths of a pixel without scattering).

Flagged frames keep their pixel position but get no depth. When more than
5% of the frames from the first detection on are flagged, or g fails, the
trajectory as a whole cannot be trusted: no trajectory, and the reason.
"""

from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np
import pandas as pd
from scipy.signal import savgol_coeffs, savgol_filter

from granimpact.constants import G_M_S2
from granimpact.errors import InputError
from granimpact.formats import Trajectory
from granimpact.kinematics import (
    G_TOLERANCE,
    default_savgol_window,
    fit_free_fall,
    savgol_derivatives,
    savgol_velocity_errors,
)
from tracking.calibrate import scale_from_radii
from tracking.kinematics import Gravity, gravity_angle
from tracking.result import FLAGS

MAX_FLAGGED = 0.05
"""Largest share of flagged frames (from the first detection on) a trusted trajectory has."""

ROUGH = 0.5
"""Largest roughness of the surface found, in projectile radii, that is trusted (a bed's
surface is rough by about a grain's radius: 0.1 of the paper's projectile's, 0.35 of the
small one of the simulator's tiny preset)."""

MAX_SCATTER = 0.08
"""Largest frame-to-frame scatter of the centre after impact, px, that passes unflagged."""

MAX_V0_ERR = 0.005
"""Largest relative error of v0 that passes unflagged (the accuracy target of v0), at
:data:`V0_K` standard errors."""

V0_K = 2.0
"""Standard errors of v0 the target must hold at to pass unflagged: a 95% interval (at one, a
v0 quoted 1.2275 +- 0.0040 m/s, 0.32%, passed, and was 0.69% off: held-out seed 13077, its
surface row 1.4 px off against the 0.67 px quoted)."""

MAX_AREA_SHIFT = 0.075
"""Largest change of the disk's area radius after impact from the free fall's, px, that passes
unflagged: coverage gained (or lost) on one side of the edge moves the centre by up to twice
the radius's change, so this is half the centre's accuracy target among grains (0.15 px): a
larger change allows a bias beyond the target."""

MIN_EDGE_SHARE = 0.2
"""Smallest share of the edge with contrast (``contrast``) of a frame among the grains whose
centre counts as resting on enough of the edge: where a mid-grey projectile is hugged by grains
of its own grey, or by grains with gaps of a third grey between, only a few directions measure
the edge, and their errors move the centre whole (over the robustness benchmark's draws such
frames were off by 0.18 px RMS, against 0.04 px where a third of the edge or more has
contrast; a disk at rest for thousands of frames among grains that close in on it, under a
tenth of its edge with contrast, was off by 0.2-0.5 px RMS, up to 0.9 px, in a long
recording of ``benchmarks/long_video.py``)."""

MAX_CLIPPED = 0.2
"""Largest share of the levels just beside the projectile's edge in the free fall (outside or
inside it) at the sensor's full scale or zero that passes unflagged: where the backdrop is
brighter than the sensor reads, the edge's pixels that mix little of the projectile read the
full scale, and the disk's area reads small (rendered drops with the backdrop 1.2 to 3 times
the full scale all round: the radius 0.09-0.36 px small whatever its size, 0.25-1.0% of 36 px
and 0.13-0.54% of 67 px, unflagged before this check; a real back-lit recording, 15 frames of
a ball at 30,000 fps, has 92% of them at full scale)."""

G_SCALE_ERR = 0.001
"""Largest relative error of the free fall's g at which, where a clipped level biases the
diameter (:data:`MAX_CLIPPED`), the scale that g = 9.81 m/s^2 gives is offered instead (on
the rendered drops of that check it came within 0.01% of the truth)."""

MAX_FAINT_SHARE = 0.1
"""Largest share of the frames after impact below :data:`MIN_EDGE_SHARE` that passes
unflagged."""

MAX_SURFACE_SAMPLING = 0.5
"""Largest statistical error of the surface row, px, that passes unflagged: the mean of the
column tops of a rough bed seen over few grains is uncertain by more (one independent top
per grain width), and that error moves the instant of impact and v0 of every frame alike."""


def analyse(tracker, source, opts, fps, fps_source, name, warn):
    """Positions -> (positions, meta, Trajectory or None, reason)."""
    pos = tracker.positions()
    surf = tracker.surface
    n = len(pos)
    found = pos["found"].to_numpy()
    ox, oy = tracker.ox, tracker.oy
    meta = {
        "source": "tracking",
        "video": str(source.path),
        "fps": float(fps),
        "fps_source": fps_source,
        "container_fps": source.container_fps,
        "recording_fps_in_file": source.recording_fps,
        "bit_depth": int(source.bit_depth),
        "frames_read": int(n),
        "frames_declared": source.n_frames_declared,
        "truncated": bool(source.truncated),
        "frames_found": int(found.sum()),
        "surface_y_px": float(surf.y_px + oy),
        "surface_given": opts.surface_y_px is not None,
        "surface_roughness_px": float(surf.roughness_px),
        "surface_tilt_deg": float(surf.tilt_deg),
        "surface_confidence": float(surf.confidence),
        "surface_found": surf.describe(),
        "surface_threshold_spread_px": float(surf.threshold_spread_px),
        "roi": list(opts.roi) if opts.roi else None,
        "polarity": {-1: "dark", 1: "bright", 0: "unknown"}[tracker.seen_sign],
        # the share of the frame interval the shutter is open, from the free fall's motion
        # blur (None where no frame of it moved fast enough to measure; a whole frame used)
        "exposure_share": tracker.exposure if tracker.blur_seen else None,
        "exposure_frames": len(tracker.blur_seen),
        "options": asdict(opts),
        "pixel_convention": "centre of pixel (row i, column j) at x = j, y = i",
    }
    if not found.any():
        raise InputError(_never_found(tracker, opts, name, n))
    if tracker.blob_radius is not None and abs(tracker.blob_radius / tracker.radius_given - 1
                                               ) > 0.15:
        return pos, meta, None, (
            f"--diameter-cm {opts.diameter_m * 100:g} at --px-per-cm {opts.px_per_cm:g} "
            f"means a disk {2 * tracker.radius_given:.1f} px across, but the projectile "
            f"measures about {2 * tracker.blob_radius:.1f} px; correct one of the two options")
    reason = _not_falling(pos, found, tracker, name)
    if reason:
        return pos, meta, None, reason
    scale = scale_from_radii(tracker.clean_radii, diameter_m=opts.diameter_m,
                             px_per_cm=opts.px_per_cm)
    if opts.px_per_cm is None and not np.isfinite(scale.diameter_px):
        return pos, meta, None, (
            "the projectile was never seen whole above the bed, so its diameter in pixels "
            "(the scale) could not be measured; pass --px-per-cm")
    if tracker.radius_given is not None and np.isfinite(scale.diameter_px):
        if abs(scale.diameter_px / (2 * tracker.radius_given) - 1) > 0.1:
            return pos, meta, None, (
                f"--diameter-cm {opts.diameter_m * 100:g} at --px-per-cm {opts.px_per_cm:g} "
                f"means a disk {2 * tracker.radius_given:.1f} px across, but the projectile "
                f"measures {scale.diameter_px:.1f} px; correct one of the two options")
    radius = scale.diameter_px / 2 if np.isfinite(scale.diameter_px) else tracker.radius
    clip_out, clip_in = (np.median(tracker.clipped, axis=0) if tracker.clipped else (0.0, 0.0))
    meta["edge_clipped_share"] = {"outside": float(clip_out), "inside": float(clip_in)}
    clipped = max(clip_out, clip_in) > MAX_CLIPPED
    if clipped:
        out = clip_out >= clip_in
        then = ("and the scale from it with it (in rendered drops, the radius by 0.1-0.35 "
                "px with the backdrop 1.2-3 times the full scale: 0.25-1.0% at 36 px, 1.4% at "
                "13 px); give --px-per-cm from a ruler in the view (or the free fall's, where "
                "offered), or film with the levels within the sensor's range"
                if scale.source == "diameter" else
                "; the scale is the one given, and the bottom's row is taken from its radius, "
                "not from the image's")
        warn.append(f"{name}: in the free fall {100 * max(clip_out, clip_in):.0f}% of the "
                    f"levels just {'outside' if out else 'inside'} the projectile's edge read "
                    "the sensor's full scale or zero ("
                    + ("a backdrop that saturates it" if out else "a projectile beyond its "
                       "range") + "): the edge's pixels that would lie beyond the clipped level "
                    f"read it, so the disk's diameter ({2 * radius:.2f} px) reads "
                    f"{'small' if out else 'large'} {then}")
    if surf.n_columns and surf.roughness_px > ROUGH * radius:
        return pos, meta, None, (
            f"{name}: the bed's surface found in the first frame is too ragged to trust "
            f"({surf.describe()}: the roughness is {surf.roughness_px / radius:.0%} of the "
            f"radius of the disk followed, {2 * radius:.1f} px across, first found in frame "
            f"{int(pos['frame'].to_numpy()[found][0])}, where grains give about a grain's "
            "radius); a grain kind may be too close to the backdrop's grey, or the disk "
            "followed a grain. Pass --surface-y-px (or --roi around the impact), or point at "
            "the projectile with --start-frame N --start-xy X,Y")
    mpp = scale.m_per_px
    if clipped and scale.source == "px_per_cm":
        # the bottom's row from the given scale's radius: the clipped edge's is biased (by
        # 0.1-0.35 px on rendered drops; v0 0.2-0.35% off through the impact's instant)
        radius = 0.5 * opts.diameter_m / mpp
    meta.update(m_per_px=mpp, m_per_px_err=scale.m_per_px_err, scale_source=scale.source,
                diameter_px=scale.diameter_px, diameter_px_err=scale.diameter_px_err,
                diameter_frames=scale.n_frames, diameter_m=opts.diameter_m,
                radius_px=radius)
    frames = pos["frame"].to_numpy()
    x = pos["x_px"].to_numpy() - ox
    y = pos["y_px"].to_numpy() - oy
    fit_rows = pos["flag"].isin(["ok", "low_contrast"]).to_numpy()

    # gravity's direction: from the frames clear above the (tilted) surface line
    line = surf.row_at(np.where(np.isfinite(x), x, surf.x_mean_px))
    first_in = np.flatnonzero(found & (y + radius >= line))
    # clear of the grains under the column where it comes down (a drop's column moves by
    # a few pixels at most)
    meets = first_in[0] if len(first_in) else np.flatnonzero(found)[-1]
    guard = surf.guard_at(x[meets], radius)
    meta["free_fall_clearance_px"] = guard
    clear = fit_rows & (y + radius < line - guard)
    if len(first_in):
        clear &= frames < frames[first_in[0]]
    if opts.rotation_deg is not None:
        grav = Gravity(float(opts.rotation_deg), 0.0, "given")
    else:
        grav = gravity_angle(frames[clear], x[clear], y[clear])
    sin_t, cos_t = grav.unit()
    meta["rotation"] = {**asdict(grav),
                        "definition": "gravity along (sin, cos) of the angle in image (x, y); "
                                      "depths are taken along it"}
    # a level bed is perpendicular to gravity: gravity along (sin a, cos a) in (x, y down)
    # makes the surface's row fall by tan(a) per column to the right, a tilt of -a
    if grav.source not in ("given", "none") and abs(grav.angle_deg + surf.tilt_deg) > max(
            1.0, 3 * grav.angle_err_deg) and surf.n_columns:
        warn.append(f"{name}: the free fall points {grav.angle_deg:+.2f} deg from the image's "
                    f"vertical, so a level bed would be tilted {-grav.angle_deg:+.2f} deg, but "
                    f"its surface is tilted {surf.tilt_deg:+.2f} deg; a bed "
                    "not level, or a throw that was not a drop (--rotation-deg sets the angle)")
    v = x * sin_t + y * cos_t  # along gravity, px
    surface_v = surf.x_mean_px * sin_t + surf.y_px * cos_t
    bottom = v + radius
    # statistical error of the mean column top (neighbouring columns share a grain: one
    # independent top per correlation length), and the definition's own uncertainty (the
    # half-level crossing of a grain edge: about 0.5 px on rendered footage)
    surf_sampling = surf.roughness_px / math.sqrt(
        max(surf.n_columns / max(surf.correlation_columns, 1.0), 1.0)) if surf.n_columns else 0.0
    # and, where the surface was found again with half the threshold (a grain kind near
    # it) and the two searches disagree, their distance: compression's ripples above the
    # grains may be what the lower one found
    surf_err = math.hypot(surf_sampling, 0.5, surf.threshold_spread_px) if surf.n_columns \
        else 0.0
    # the depth is measured along gravity from the surface line's centre: where the
    # projectile comes down, an error of gravity's direction moves the surface by the
    # lever arm times it (no bed given: 0.34 px and the impact 0.31 frame off, quoted to
    # 0.002, on a drop 0.6 degree from the vertical, agg_footage seed 29)
    lever_err = _lever_err(surf, grav, x[meets], radius)
    # and the disk's bottom's own row, common to every frame (its centre and radius
    # refined as a circle: 0.001-0.05 px off on clean footage where nothing else was,
    # quoted to 0.0001-0.01 px by the fit alone, agg_footage seeds 0-239 without a bed)
    ref_err = math.hypot(surf_err, lever_err, _BOTTOM_PX)
    ff = fit_free_fall(frames[fit_rows], bottom[fit_rows], surface_y_px=surface_v,
                       surface_err_px=ref_err, guard_px=guard)
    if not ff:
        # a projectile that never reaches the bed can only be judged on all its frames
        if "never reaches" in ff.reason:
            ff_all = fit_free_fall(frames[found], bottom[found], surface_y_px=surface_v)
            if not ff_all and "never reaches" not in ff_all.reason:
                ff = ff_all
        if "does not reach the surface" in ff.reason:
            return pos, meta, None, _short_of_surface(ff, frames[fit_rows], bottom[fit_rows],
                                                     surface_v)
        return pos, meta, None, ff.reason
    g_px = ff.g_px_per_frame2
    g_fit = g_px * mpp * fps**2
    g_err = ff.g_px_per_frame2_err * mpp * fps**2
    meta.update(g_fit_m_s2=g_fit, g_fit_err_m_s2=g_err)
    reason = _check_g(g_fit, g_err, fps, fps_source, opts, mpp, clipped=clipped,
                      fitted=ff.frames)
    if reason:
        return pos, meta, None, f"{name}: {reason}"
    if (clipped and scale.source == "diameter"
            and g_err < G_SCALE_ERR * G_M_S2):
        # the scale the clipped edge does not bias: g known, the rate trusted
        ppc_g = 0.01 * g_fit / (mpp * G_M_S2)
        rate = "the file's rate" if fps_source == "file" else "the rate given"
        warn.append(f"{name}: with g = {G_M_S2} m/s^2 and {rate} ({fps:.6g} fps), the "
                    f"free fall alone gives a scale of {ppc_g:.5g} px/cm, "
                    f"{100 * (g_fit / G_M_S2 - 1):+.2f}% from the clipped diameter's "
                    f"{0.01 / mpp:.5g} (to {100 * g_err / g_fit:.2f}%): where the fall is "
                    "free (no drag, nothing rubbing on the cell's walls) and the rate right, "
                    f"--px-per-cm {ppc_g:.5g} gives the trajectory a scale the clipping does "
                    "not bias")
    if g_err > G_TOLERANCE * G_M_S2:
        warn.append(f"{name}: the free fall is too short to check the recording rate and the "
                    f"scale (g = {g_fit:.1f} +- {g_err:.1f} m/s^2); v0 and the impact take "
                    f"g = {G_M_S2} as known")
    # v0 and the impact from the free fall with g known (two parameters, not three): the
    # free fit above is the check of the rate and the scale
    ff_g = fit_free_fall(frames[fit_rows], bottom[fit_rows], surface_y_px=surface_v,
                         surface_err_px=ref_err, guard_px=guard,
                         g_px_per_frame2=G_M_S2 / (mpp * fps**2))
    if ff_g:
        meta["free_fall_free_g"] = {"impact_frame": ff.impact_frame,
                                    "v0_m_s": ff.v0_px_per_frame * mpp * fps,
                                    "rms_px": ff.rms_px}
        ff = ff_g
    v0 = ff.v0_px_per_frame * mpp * fps
    v0_fit_err = ff.v0_px_per_frame_err * mpp * fps
    rel_scale = scale.m_per_px_err / mpp if mpp else 0.0
    v0_err = math.hypot(v0_fit_err, v0 * rel_scale)
    k0 = ff.impact_frame
    # the surface row's share of v0's error: a slow drop meets the bed slowly, so a given
    # error of the row moves the instant of impact, and v0 with it, the more
    v0_surface_err = ff.g_px_per_frame2 * ref_err / ff.v0_px_per_frame * mpp * fps
    pivot = _pivot_shift(surf, grav, x, clear, radius)
    meta["surface_pivot_shift_px"] = pivot
    if pivot > _PIVOT_PX and pivot / ff.v0_px_per_frame > 0.5:
        warn.append(
            f"{name}: the instant of impact rests on gravity's direction: the bed's surface "
            f"is tilted {surf.tilt_deg:+.2f} deg where the free fall points "
            f"{grav.angle_deg:+.2f} deg from the image's vertical (a level bed would be "
            f"tilted {-grav.angle_deg:+.2f} deg), and where the projectile meets it the two "
            f"put the surface {pivot:.2f} px apart along gravity, "
            f"{pivot / ff.v0_px_per_frame:.1f} frame(s) of the impact; --rotation-deg sets "
            "the angle where it is known")

    flags = pos["flag"].to_numpy().astype(object)
    radii = pos["radius_px"].to_numpy()
    bad_d = found & (flags != "edge") & (np.abs(radii / radius - 1) > 0.08)
    flags[bad_d] = "diameter"
    bad_j = _jumps(frames, x, y, found & ~bad_d, k0, v_max=1.5 * ff.v0_px_per_frame + 2.0,
                   g_px=ff.g_px_per_frame2)
    flags[bad_j] = "jump"
    pos["flag"] = flags
    located = np.isin(flags, _LOCATED)
    first = int(np.argmax(found))
    span = flags[first:]
    n_span = len(span)
    lost = int(np.sum(span == "not_found"))
    n_flagged = int(np.sum(np.isin(span, ("not_found", "diameter", "jump"))))
    checks = {
        "g": {"passed": True, "value_m_s2": g_fit, "err_m_s2": g_err,
              "limit": f"within {100 * G_TOLERANCE:g}% of {G_M_S2} (or 3 sigma)"},
        "diameter": {"passed": not bad_d.any(), "frames": int(bad_d.sum()),
                     "limit": "within 8% of the measured diameter"},
        "continuity": {"passed": not bad_j.any(), "frames": int(bad_j.sum()),
                       "limit": "within max(1 px, 6 sigma) of a local parabola"},
        "followed": {"passed": lost == 0, "frames_not_found": lost,
                     "limit": "found in every frame from the first detection on"},
        "free_fall_rms": {"passed": ff.rms_px < 1.0, "value_px": ff.rms_px,
                          "limit": "below 1 px"},
    }
    cut = frames[flags == "edge_lost"]
    checks["edge"] = {"passed": not len(cut), "frames": int(len(cut)),
                      "limit": "placed wherever it is cut by the frame's edge"}
    if len(cut):
        after = not np.any(found & (frames > cut.max()))
        warn.append(f"{name}: in {len(cut)} frame(s) ({_ranges(cut)}) the disk is cut by the "
                    "frame's edge and too little of its edge in view has contrast to place it: "
                    f"those frames have no depth{' and the trajectory ends there' if after else ''}"
                    "; frame the camera to hold the whole path")
    early = _unplaced_entry(frames, x, y, found, flags, clear, ff, surface_v, radius,
                            (sin_t, cos_t), (tracker.h, tracker.w))
    checks["entry"] = {"passed": not len(early), "frames": int(len(early)),
                       "limit": "placed in every frame before the first detection whose "
                                "centre the free fall's path puts in view"}
    if len(early):
        warn.append(f"{name}: in {len(early)} frame(s) before the first detection "
                    f"({_ranges(early)}) the free fall's path puts the projectile's centre in "
                    "view, but it was not placed there (a disk entering through the frame's "
                    "edge, found only once more of it was in view): those frames have no "
                    "position")
    scatter = _scatter(frames, x, y, np.isin(flags, ("ok", "low_contrast")) & (frames > k0 + 2))
    checks["precision"] = {"passed": not scatter > MAX_SCATTER, "value_px": scatter,
                           "limit": f"scatter about a smooth path after impact below "
                                    f"{MAX_SCATTER} px"}
    among = np.isin(flags, ("ok", "low_contrast")) & (frames > k0 + 2) & np.isfinite(radii)
    shift = float(np.median(radii[among]) - radius) if among.sum() >= 5 else float("nan")
    checks["area"] = {"passed": not abs(shift) > MAX_AREA_SHIFT, "value_px": shift,
                      "limit": f"area radius after impact within {MAX_AREA_SHIFT} px of the "
                               "free fall's"}
    contrast = pos["contrast"].to_numpy()
    # a disk the frame's edge cuts rests on its edge in view alone: leaving the frame's
    # bottom among grains, with a fifth of its edge measured, it was placed up to 1.1 px
    # off with nothing to say so (held-out seed 18278)
    after = np.isin(flags, ("ok", "low_contrast", "edge")) & (frames > k0 + 2)
    faint = after & (contrast < MIN_EDGE_SHARE)
    faint_share = float(faint.sum() / after.sum()) if after.any() else 0.0
    checks["edge_share"] = {"passed": not faint_share > MAX_FAINT_SHARE,
                            "frames": int(faint.sum()), "share": faint_share,
                            "limit": f"at most {100 * MAX_FAINT_SHARE:g}% of the frames after "
                                     f"impact with under {100 * MIN_EDGE_SHARE:g}% of the "
                                     "edge measured"}
    checks["v0"] = {"passed": not V0_K * v0_err > MAX_V0_ERR * v0, "value_rel": v0_err / v0,
                    "surface_share_rel": v0_surface_err / v0,
                    "limit": f"{V0_K:g} standard errors of v0 below {100 * MAX_V0_ERR:g}% of it"}
    checks["surface"] = {"passed": not surf_sampling > MAX_SURFACE_SAMPLING,
                         "value_px": surf_sampling,
                         "limit": f"statistical error of the surface row below "
                                  f"{MAX_SURFACE_SAMPLING} px"}
    meta["checks"] = checks
    meta["column_from_path_frames"] = [int(k) for k in tracker.column_from_path]
    meta["column_fitted_frames"] = sorted(tracker.column_fitted)
    meta["area_radius_shift_px"] = shift
    meta["flagged_frames"] = n_flagged
    meta["trusted"] = n_flagged <= MAX_FLAGGED * n_span and checks["free_fall_rms"]["passed"]
    meta["centre_scatter_px"] = scatter
    if not checks["precision"]["passed"]:
        warn.append(f"{name}: among the grains the centre scatters by {scatter:.2f} px about a "
                    "smooth path (frame to frame); expect errors of that size or more there")
    if not checks["area"]["passed"]:
        warn.append(f"{name}: among the grains the disk's area radius is {abs(shift):.2f} px "
                    f"{'larger' if shift > 0 else 'smaller'} than in the free fall: part of "
                    "what surrounds it is read as the disk's edge (or the reverse) on some "
                    "side; the centre is held to the circle the other directions agree on "
                    "where they are enough, but where they are not it can move by up to "
                    f"{2 * abs(shift):.2f} px there")
    if not checks["edge_share"]["passed"]:
        warn.append(f"{name}: in {int(faint.sum())} of the {int(after.sum())} frames after "
                    f"impact ({_ranges(frames[faint])}) under {100 * MIN_EDGE_SHARE:g}% of the "
                    "projectile's edge stands out from what touches it (grains of its grey, or "
                    "a third grey in the gaps beside it) or is in view: the centre there rests "
                    "on a few directions and can be off by a few tenths of a pixel (up to "
                    "about one where under a tenth of it does) without scattering")
    if not checks["v0"]["passed"]:
        spread = surf.threshold_spread_px
        slow = ("(a slow drop reaches the bed slowly, so the error of the surface's depth "
                "moves the impact, and v0, the more")
        if v0_surface_err <= 0.5 * v0_err:
            surface_said = "mostly the free fall's fit: film more of the fall"
        elif lever_err > surf_err:
            surface_said = (
                f"mostly gravity's direction, {grav.angle_deg:+.2f} +- "
                f"{grav.angle_err_deg:.2f} deg from the image's vertical, along which the "
                f"depth is measured from the surface line's centre: {lever_err:.2f} px where "
                f"the projectile comes down {slow}); --rotation-deg, if the camera's angle "
                "is known, narrows it")
        else:
            surface_said = (f"mostly the surface row's {surf_err:.2f} px {slow}"
                            + (f"; the row found with half the threshold, which a grain "
                               f"kind near it calls for, lies {spread:.2f} px from the one "
                               "found with the whole, and on a compressed frame its "
                               "ripples above the grains cross the lower one"
                               if spread > 0.25 else "")
                            + "); --surface-y-px, if it is known better, narrows it")
        warn.append(f"{name}: v0 = {v0:.4f} +- {v0_err:.4f} m/s, an uncertainty of "
                    f"{100 * v0_err / v0:.2f}%: its 95% interval (+-{100 * V0_K * v0_err / v0:.2f}"
                    f"%) reaches beyond {100 * MAX_V0_ERR:g}%: {surface_said}")
    if not checks["surface"]["passed"]:
        n_ind = surf.n_columns / max(surf.correlation_columns, 1.0)
        warn.append(
            f"{name}: the bed's surface row is uncertain by {surf_err:.2f} px: its roughness "
            f"({surf.roughness_px:.1f} px) is seen over only {n_ind:.0f} grain widths "
            f"({surf.n_columns} columns, {surf.correlation_columns:.0f} to a grain), so the "
            f"instant of impact is uncertain by {ff.impact_frame_err:.2f} frame(s) and v0 by "
            f"{100 * v0_err / v0:.2f}%, every depth by the row's error; --surface-y-px, if "
            "the bed's height is known better, or a view holding more of the bed narrows it")
    if not meta["trusted"]:
        what = "; ".join(f"{k}: {_said(k, c)}" for k, c in checks.items() if not c["passed"])
        return pos, meta, None, (
            f"{name}: the trajectory cannot be trusted: {n_flagged} of the {n_span} frames from "
            f"the first detection on failed a check ({what}); see the positions and the "
            "failing frames written beside them, and give --start-frame/--start-xy, --roi, "
            "--surface-y-px or --px-per-cm")
    if n_flagged:
        warn.append(f"{name}: {n_flagged} frame(s) flagged and left without a depth ("
                    + "; ".join(f"{k}: {_said(k, c)}" for k, c in checks.items()
                                if not c["passed"]) + ")")

    t = (frames - k0) / fps
    y_m = np.where(located, (bottom - surface_v) * mpp, np.nan)
    window = opts.savgol_window or default_savgol_window(fps)
    vel, acc = savgol_derivatives(t, y_m, window=window, split_at=0.0)
    errors = _depth_errors(frames, v, ff, k0, np.isin(flags, ("ok", "low_contrast")))
    noise_m = np.where(t < 0, errors["centre_free_fall_px"],
                       errors["centre_after_impact_px"]) * mpp
    y_err = np.where(located, np.sqrt(noise_m**2 + (ref_err * mpp) ** 2
                                      + (y_m * rel_scale) ** 2), np.nan)
    v_err = np.hypot(savgol_velocity_errors(t, y_m, noise_m, window=window, split_at=0.0),
                     vel * rel_scale)
    errors.update(surface_px=surf_err, gravity_lever_px=lever_err, bottom_px=_BOTTOM_PX,
                  scale_rel=rel_scale)
    data = pd.DataFrame({
        "frame": frames, "t_s": t,
        "x_px": pos["x_px"].to_numpy(), "y_px": pos["y_px"].to_numpy(),
        "y_m": y_m, "v_m_s": vel, "a_m_s2": acc, "y_err_m": y_err, "v_err_m_s": v_err,
        "found": found, "flag": flags, "score": pos["score"].to_numpy(),
        "contrast": pos["contrast"].to_numpy(), "radius_px": radii,
    })
    meta.update(
        v0_m_s=v0, v0_err_m_s=v0_err, v0_fit_err_m_s=v0_fit_err,
        impact_frame=k0, impact_frame_err=ff.impact_frame_err,
        t_impact={"frame": k0, "frame_err": ff.impact_frame_err,
                  "definition": "the fitted free fall's bottom reaches the surface, along "
                                "gravity"},
        free_fall_frames=[int(ff.frames[0]), int(ff.frames[-1])],
        free_fall_rms_px=ff.rms_px,
        savgol_window=int(window), savgol_polyorder=2,
        depth_errors={**errors, "definition": _ERRORS_SAID},
        columns={"found": "projectile located in this frame",
                 "flag": "|".join(FLAGS),
                 "score": "match quality of the coarse detection, 1 - rms / contrast "
                          "(NaN: found by its outline)",
                 "contrast": "fraction of the edge with usable contrast",
                 "radius_px": "radius from the coverage map's area, px",
                 "y_err_m": "standard error of y_m: the centre's frame-to-frame error, the "
                            "surface row's, gravity's direction's, the bottom row's own and "
                            "the scale's (depth_errors)",
                 "v_err_m_s": "standard error of v_m_s: the centre's frame-to-frame error "
                              "through the Savitzky-Golay filter, and the scale's"},
    )
    return pos, meta, Trajectory(data=data, meta=meta, name=name), ""


_LOCATED = ("ok", "edge", "low_contrast")

_ERRORS_SAID = (
    "y_err_m = sqrt(c^2 + s^2 + l^2 + b^2) m_per_px (+) |y_m| scale_rel, v_err_m_s = "
    "c m_per_px through the Savitzky-Golay filter (+) |v_m_s| scale_rel: c the centre's "
    "error along gravity measured on this trajectory (before impact from the free fall's "
    "residuals, after it from the scatter about a local parabola), independent from frame "
    "to frame; s the surface row's (surface_px), l gravity's direction's where the "
    "projectile comes down (gravity_lever_px: the depth is taken along it from the surface "
    "line's centre) and b the projectile's bottom row's own (bottom_px), common to every "
    "frame; scale_rel the scale's relative error. A steady bias of the centre among the "
    "grains (the area check's) is not in them.")


def _depth_errors(frames, along, ff, k0, usable):
    """The centre's frame-to-frame error along gravity, px, before and after impact.

    Before impact: the RMS residual of the free fall's fit (g known, two parameters),
    corrected for them. After: the RMS residual about a local parabola (9 frames), divided
    by ``sqrt(1 - c0)`` with ``c0`` the smoothing filter's central weight (the residual of
    a linear smoother leaves that share of the variance). Where too few frames follow the
    impact for that, the free fall's.
    """
    n = len(ff.frames)
    before = float(ff.rms_px) * math.sqrt(n / max(n - 2, 1))
    use = usable & (frames > k0 + 2)
    res = _scatter(frames, np.where(np.isfinite(along), 0.0, np.nan), along, use)
    after = res / math.sqrt(1.0 - savgol_coeffs(9, 2)[4]) if np.isfinite(res) else before
    return {"centre_free_fall_px": before, "centre_after_impact_px": float(after)}


def _unplaced_entry(frames, x, y, found, flags, clear, ff, surface_v, radius, unit, shape):
    """Frames before the first detection, not placed, whose centre the free fall puts in view.

    The fall (with g known) carried back from the fitted impact, held at its vertex before
    the release; across gravity, the line through the first clear frames. In the region's
    pixels, against its shape (h, w)."""
    before = (frames < frames[int(np.argmax(found))]) & (flags == "not_found")
    if not before.any() or clear.sum() < 2:
        return frames[:0]
    sin_t, cos_t = unit
    k = frames[before].astype(float)
    g, v0, k0 = ff.g_px_per_frame2, ff.v0_px_per_frame, ff.impact_frame
    dk = np.maximum(k, k0 - v0 / g if g > 0 else -np.inf) - k0
    v = surface_v - radius + v0 * dk + 0.5 * g * dk * dk  # the centre, along gravity
    kc = frames[clear][:10]
    uc = (x * cos_t - y * sin_t)[clear][:10]
    u = np.polyval(np.polyfit(kc, uc, 1), k) if len(kc) >= 3 else np.full_like(k, uc.mean())
    px, py = u * cos_t + v * sin_t, v * cos_t - u * sin_t
    h, w = shape
    view = (px >= -0.5) & (px <= w - 0.5) & (py >= -0.5) & (py <= h - 0.5)
    return frames[before][view]


def _ranges(frames) -> str:
    """Frame numbers as runs: '3-7, 12'."""
    runs = np.split(frames, np.flatnonzero(np.diff(frames) > 1) + 1)
    return ", ".join(f"{r[0]}-{r[-1]}" if len(r) > 1 else f"{r[0]}" for r in runs)


def _said(key, check):
    if "value_rel" in check:
        return f"{100 * check['value_rel']:.2f}%"
    if "value_px" in check:
        return f"{check['value_px']:+.2f} px" if key == "area" else f"{check['value_px']:.2f} px"
    n = check.get("frames", check.get("frames_not_found"))
    return f"{n} frame(s)"


def _never_found(tracker, opts, name, n):
    if tracker.start_failed:
        x, y = opts.start_xy
        return (f"{name}: the projectile was not found at --start-xy {x:g},{y:g} in frame "
                f"{tracker.start_frame}: {tracker.start_failed}; pass its centre in that "
                "frame (and --px-per-cm if the disk's size is not clear)")
    expect = (f"a disk about {2 * tracker.radius_given:.0f} px across "
              f"(--diameter-cm {opts.diameter_m * 100:g} at --px-per-cm {opts.px_per_cm:g})"
              if tracker.radius_given else "a round disk above the bed that differs from "
              "the backdrop")
    where = (f" inside --roi {','.join(map(str, opts.roi))} (widen it to hold the "
             "projectile's path)" if opts.roi else "")
    return (f"{name}: the projectile was not found in any of the {n} frames{where}; the "
            f"detector looked for {expect}. Check --px-per-cm and --diameter-cm, or point at "
            "it with --start-frame N --start-xy X,Y")


_PIVOT_PX = 0.5
"""How far apart along gravity the surface line and the level through its centre may lie
where the projectile meets the bed before the impact's instant is warned of
(:func:`_pivot_shift`), px."""


_BOTTOM_PX = 0.05
"""Error of the projectile's bottom row common to every frame, px: what the refinement of
a disk's circle leaves on clean footage (:func:`analyse`)."""


def _short_of_surface(ff, frames, bottom, surface_v):
    """The reason of a free fall that does not reach the surface row in time, with how far
    short of it the fall fitted above it stands where the bottom first reaches it."""
    reached = np.isfinite(bottom) & (bottom >= surface_v)
    k_in = float(frames[np.argmax(reached)])
    x = k_in - ff.k_ref
    short = surface_v - float(ff.coef[0] + ff.coef[1] * x + ff.coef[2] * x * x)
    said = (f"where the bottom first reaches the surface row (frame {k_in:g}) the free fall "
            f"fitted to the {len(ff.frames)} frames above it is {short:.2f} px short of it"
            if short > 0 else f"the free fall fitted to the {len(ff.frames)} frames above "
            "the surface row turns back before it")
    return (f"{ff.reason.split(';')[0]}: {said}; the projectile was lost near impact, or "
            "its bottom reads deep as it nears the grains (the frames within the clearance "
            "are not fitted), or the surface row is off along gravity's direction "
            "(--surface-y-px, --rotation-deg)")


def _lever_err(surf, grav, x_meets, radius):
    """The error of the surface's depth along gravity where the projectile comes down
    (column ``x_meets``) from the error of gravity's direction: the lever arm from the
    surface line's centre, through which the depth is measured, times that error, px
    (0 where the direction is given or not measured)."""
    if grav.source in ("given", "none") or not math.isfinite(grav.angle_err_deg):
        return 0.0
    sin_t, _ = grav.unit()
    x_hit = float(x_meets) + radius * sin_t
    return abs(x_hit - surf.x_mean_px) * math.radians(grav.angle_err_deg)


def _pivot_shift(surf, grav, x, clear, radius):
    """How far apart along gravity, where the projectile meets the bed, the surface line
    found and the level (perpendicular to gravity) through the line's centre lie, px.

    The depth is measured along gravity from the line's centre (its point at the columns'
    mean), as if the bed were level; where the line's tilt and the free fall's direction
    disagree, the line at the impact's column is elsewhere by this much, and which of the
    two is right the frames do not say (a gravity 0.21 degree off put it 0.9 px off, the
    impact 2.06 frames early, for a drop 250 px from the centre: agg_footage seed 230; the
    surface's depth taken at the impact's column instead, the tilt's own errors moved v0
    by up to 0.75% on beds turned 3 degrees). 0 where the surface is given or gravity's
    direction is, or where the two agree within twice their errors."""
    if not surf.n_columns or grav.source in ("given", "none") or not clear.any():
        return 0.0
    # the two disagree beyond their errors: the line's slope from columns spread over the
    # frame's width (n of them, neighbours alike over the correlation length), the fall's
    # angle as fitted; on a narrow bed of coarse grains the line's tilt is 1-2 degrees
    # uncertain (a test draw, 336 px wide, grains 21-26 px across: +1.59 degrees found
    # where the fall says +0.03), and then the level through its centre is the reading
    width = surf.n_columns / max(surf.confidence, 1e-9)
    n_eff = max(surf.n_columns / max(surf.correlation_columns, 1.0), 2.0)
    tilt_err = math.degrees(surf.roughness_px * math.sqrt(12.0 / n_eff) / width)
    angle_err = grav.angle_err_deg if math.isfinite(grav.angle_err_deg) else 0.0
    if abs(grav.angle_deg + surf.tilt_deg) <= 2.0 * math.hypot(tilt_err, angle_err):
        return 0.0
    sin_t, cos_t = grav.unit()
    x_hit = float(np.median(x[clear][-3:])) + radius * sin_t
    return abs((x_hit - surf.x_mean_px) * (sin_t + math.tan(math.radians(surf.tilt_deg))
                                            * cos_t))


def _not_falling(pos, found, tracker, name):
    """The reason what was followed is not the projectile in its fall, or ''.

    Every measurement of the run (the scale, gravity's direction, v0, the impact) rests on
    the free fall above the bed; a first detection that finds something else (a grain
    thrown up, or the projectile already in the bed, in a recording that begins after the
    impact or in which the falling disk is the backdrop's grey) fails the later checks for
    reasons that name the wrong cause (the surface measured against a grain's radius,
    gravity's direction from an ejected grain's rise). Three things say so at once: the first
    frame found already touches the surface, the frames found before touching it rise, or
    what was found was seen in under three frames, none near the surface."""
    surf = tracker.surface
    r = tracker.blob_radius or tracker.radius or 0.0
    k = pos["frame"].to_numpy()[found]
    x = pos["x_px"].to_numpy()[found] - tracker.ox
    y = pos["y_px"].to_numpy()[found] - tracker.oy
    guard = surf.guard_at(float(np.median(x)), r)
    touches = y + r >= surf.row_at(x) - guard
    n_pre = int(np.argmax(touches)) if touches.any() else len(k)
    where = (f"in frame {int(k[0])} at ({x[0] + tracker.ox:.0f}, {y[0] + tracker.oy:.0f}) px, "
             f"{2 * r:.1f} px across")
    hint = ("point at the projectile in a frame of its fall with --start-frame N "
            "--start-xy X,Y (a recording that begins after the impact holds no free fall to "
            "measure v0, the impact and the scale from)")
    if n_pre == 0:
        given = surf.reason == "given"
        found_at = (f"--surface-y-px {surf.y_px + tracker.oy:g}" if given else surf.describe())
        return (f"{name}: the projectile was not found falling above the bed: the first "
                f"thing followed, {where}, already touches the bed's surface ({found_at}): "
                + ("check --surface-y-px, or it is " if given else "")
                + f"a grain, or the projectile after the impact; {hint}")
    if n_pre == len(k) < 3:
        # seen once or twice and never near the bed: no fall to measure (a recording begun
        # 10 frames after the impact, a grain thrown up found in one frame)
        return (f"{name}: the projectile was not found falling above the bed: the only thing "
                f"followed, {where}, was found in {len(k)} frame{'s' if len(k) > 1 else ''} "
                f"and never near the surface ({surf.describe()}): no fall to measure; {hint}")
    if n_pre >= 3:
        slope = np.polyfit(k[:n_pre], y[:n_pre], 1)[0]
        rise = -slope * (k[n_pre - 1] - k[0])
        if rise > 1.0:
            return (f"{name}: the projectile was not found falling above the bed: the first "
                    f"thing followed, {where}, rises {rise:.1f} px over frames {int(k[0])}-"
                    f"{int(k[n_pre - 1])} before it reaches the surface: not a projectile "
                    f"falling (a grain thrown up by the impact, perhaps); {hint}")
    return ""


def _check_g(g_fit, g_err, fps, fps_source, opts, mpp, clipped=False, fitted=()):
    """The reason the free fall's g rules the run out, or ''. ``clipped``: a level beside
    the projectile's edge is clipped (:data:`MAX_CLIPPED`), whose bias differs between the
    disk's sides where the light changes along the path, and bends it (overexposed draw
    22035: 0.05 px over a 24 ms fall, g 9% low). ``fitted``: the frames the fit used;
    over a short span of them the reason also says how small a smooth bias of the centre
    would bend the fall as much (held-out agg_footage seed 4042, a blurred disk over 10
    frames: the centres 0.05 px off and bending, g 20% low at the right rate)."""
    off = abs(g_fit / G_M_S2 - 1)
    if g_fit > 0 and (off <= G_TOLERANCE or abs(g_fit - G_M_S2) <= 3 * g_err):
        return ""
    scale = (f"the scale ({0.01 / mpp:.3f} px/cm, "
             f"{'given' if opts.px_per_cm is not None else 'from the projectile'})")
    if g_fit <= 0:
        return (f"the free fall gives g = {g_fit:.2f} m/s^2: the projectile does not "
                "accelerate downward before impact, so the frames are out of order, the "
                "image is upside down, or what was followed is not the falling projectile; "
                "no trajectory was written")
    right = fps * math.sqrt(G_M_S2 / g_fit)
    rate = f"--fps {fps:g}" if fps_source == "option" else f"the file's {fps:g} fps"
    clip = (", or the clipping the warning names: where the light changes along the path "
            "it moves the clipped edge's centre too, and bends a short fall" if clipped else "")
    # the smooth bias of the centre, px, that bends a fall over the span's half as much: a
    # fall whose parabola departs from uniform motion by under a pixel is bent by a few
    # hundredths of one
    half2 = (float(np.ptp(fitted)) / 2.0) ** 2 if len(fitted) else 0.0
    sagitta = 0.5 * G_M_S2 / (mpp * fps**2) * half2
    bias = 0.5 * abs(g_fit - G_M_S2) / (mpp * fps**2) * half2
    if 0.0 < sagitta < 1.0:
        clip += (f", or a bias of the centre: over the {len(fitted)} frames fitted "
                 f"the fall departs from uniform motion by only {sagitta:.2f} px, and a "
                 f"bias of {bias:.2f} px bending along it gives this g (motion blur, or "
                 "light changing along the path; a recording that starts earlier gives "
                 "a longer fall)")
    return (f"the free fall gives g = {g_fit:.2f} +- {g_err:.2f} m/s^2 at {rate}, "
            f"{100 * (g_fit / G_M_S2 - 1):+.0f}% from {G_M_S2}; a recording rate of "
            f"{right:.4g} fps would give {G_M_S2}: check --fps (or {scale}{clip}); no "
            "trajectory was written")


def _scatter(frames, x, y, use, window=9):
    """RMS distance of the centres from a local parabola (runs of ``window`` frames), px."""
    idx = np.flatnonzero(use & np.isfinite(x))
    if len(idx) < window:
        return float("nan")
    res = []
    for run in np.split(idx, np.flatnonzero(np.diff(frames[idx]) > 1) + 1):
        if len(run) >= window:
            res.append(np.hypot(x[run] - savgol_filter(x[run], window, 2),
                                y[run] - savgol_filter(y[run], window, 2)))
    return float(np.sqrt(np.mean(np.concatenate(res) ** 2))) if res else float("nan")


def _jumps(frames, x, y, use, k0, *, v_max, g_px=0.0):
    """Frames off a local parabola through their neighbours, or moved impossibly far.

    Impossibly far: faster than ``v_max`` (px per frame) from the previous located frame;
    and after impact, where frames were not located in between, farther from the last
    trusted frame than the projectile could go in the gap, at 1.5 times its speed there
    (the median step of the last five frames before it), gaining gravity's speed, plus
    2 px (a short run of frames found after a gap is too short for the parabola).
    """
    bad = np.zeros(len(frames), bool)
    idx = np.flatnonzero(use)
    if len(idx) < 7:
        return bad
    _gaps(frames, x, y, idx[frames[idx] >= k0], g_px, bad)
    for side in (frames[idx] < k0, frames[idx] >= k0):
        sel = idx[side]
        if len(sel) < 7:
            continue
        # consecutive runs of located frames
        brk = np.flatnonzero(np.diff(frames[sel]) > 1) + 1
        for run in np.split(sel, brk):
            if len(run) < 7:
                continue
            res = np.hypot(x[run] - savgol_filter(x[run], 7, 2),
                           y[run] - savgol_filter(y[run], 7, 2))
            sigma = 1.4826 * float(np.median(res))
            bad[run[res > max(1.0, 6.0 * sigma)]] = True
    step = np.hypot(np.diff(x[idx]), np.diff(y[idx])) / np.diff(frames[idx])
    bad[idx[1:][step > v_max]] = True
    return bad


def _gaps(frames, x, y, idx, g_px, bad, n_speed=5):
    """Mark in ``bad`` the frames after a gap farther than the motion allows (see _jumps)."""
    good = []  # trusted located frames so far
    for i in idx:
        if good and frames[i] - frames[good[-1]] > 1 and len(good) >= 2:
            last = good[-n_speed - 1:]
            dk = np.diff(frames[last])
            speed = float(np.median(np.hypot(np.diff(x[last]), np.diff(y[last])) / dk))
            gap = float(frames[i] - frames[good[-1]])
            reach = 1.5 * speed * gap + 0.5 * abs(g_px) * gap**2 + 2.0
            if math.hypot(x[i] - x[good[-1]], y[i] - y[good[-1]]) > reach:
                bad[i] = True
                continue
        good.append(i)
