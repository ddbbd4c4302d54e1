"""Subcommands ``simulate``, ``bed`` and ``bench`` (see :func:`register`)."""

from __future__ import annotations

import json

from granimpact.errors import InputError


def _floats(text: str, name: str) -> tuple[float, ...]:
    if not text:
        return ()
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InputError(
            f"`{name}` must be comma-separated numbers in s, like 0.02,0.05, got {text!r}."
        ) from None


def _windows(text: str) -> tuple[tuple[float, float], ...]:
    if text in ("", "none"):
        return ()
    out = []
    for part in text.split(";"):
        v = _floats(part, "--contact-window")
        if len(v) != 2:
            raise InputError(f"`--contact-window` takes START,END in s, got {part!r}.")
        out.append(v)
    return tuple(out)


def _simulate(args) -> int:
    from simulate import run_drop

    run = run_drop(
        args.v0, out=args.out, preset=args.preset, duration_s=args.duration, dt_s=args.dt,
        seed=args.seed, snapshot_times_s=_floats(args.snapshots, "--snapshots"),
        contact_windows_s=_windows(args.contact_window), record_interval_s=args.record_interval,
        damping=args.damping, tangential=args.tangential, bed=args.bed,
        frame_interval_s=args.frames,
        progress=not args.no_progress,
    )
    m = run.meta
    print(json.dumps({"out": str(run.path), "v0_m_s": m["v0_m_s"], "steps": m["steps"],
                      "wall_s": round(m["wall_s"], 3), "snapshots": len(m["snapshots"])}))
    return 0


def _footage(args) -> int:
    from simulate.footage import render_footage

    path = render_footage(args.run, args.out, px_per_cm=args.px_per_cm,
                          pre_impact_s=args.pre_impact, window_px=(args.width, args.height),
                          progress=not args.no_progress)
    print(json.dumps({"out": str(path), "sidecar": str(path.with_suffix(".json"))}))
    return 0


def _bed(args) -> int:
    from simulate import get_preset, prepare_bed

    pre = get_preset(args.preset)
    bed = prepare_bed(pre.bed, model=pre.model, settle_cfg=pre.settle, seed=args.seed,
                      progress=not args.no_progress)
    if args.out:
        bed.save(args.out)
    info = {k: v for k, v in bed.info.items() if k != "settle"}
    print(json.dumps({"grains": bed.n, "out": args.out, **info}))
    return 0


def _bench(args) -> int:
    from simulate import bench

    result = bench(steps=args.steps, preset=args.preset, threads=args.threads,
                   grains=args.grains, v0_m_s=args.v0)
    print(json.dumps(result))
    return 0


def register(sub) -> None:
    p = sub.add_parser("simulate", help="run the paper's MD model for one drop",
                       description="Drop the projectile into a prepared bed and record the run.")
    p.add_argument("--v0", type=float, required=True, help="impact speed, m/s (downward)")
    p.add_argument("--out", required=True, help="run folder to write")
    p.add_argument("--preset", default="paper", help="paper (default), small or tiny")
    p.add_argument("--duration", type=float, default=0.3, help="simulated time after impact, s")
    p.add_argument("--dt", type=float, default=1e-6, help="time step, s (paper: 1e-6)")
    p.add_argument("--seed", type=int, default=0, help="seed of the bed preparation")
    p.add_argument("--snapshots", default="", help="snapshot times after impact, s, e.g. "
                                                   "0.02,0.05,0.12,0.2")
    p.add_argument("--contact-window", default="0.100,0.108",
                   help="windows of per-grain projectile contacts, START,END[;START,END] in s, "
                        "or none")
    p.add_argument("--record-interval", type=float, default=1e-5,
                   help="trajectory sampling interval, s")
    p.add_argument("--damping", choices=("heaviside", "symmetric"), default=None,
                   help="normal damping: heaviside (paper) or symmetric (cross-checks)")
    p.add_argument("--tangential", choices=("viscous", "spring"), default=None,
                   help="tangential law of the run: viscous (paper, Eq. 1) or spring "
                        "(Cundall-Strack, static friction); beds always settle with the spring")
    p.add_argument("--bed", default=None, help="a prepared bed NPZ to use instead of the preset's")
    p.add_argument("--frames", type=float, default=0.0, metavar="INTERVAL_S",
                   help="keep every grain's position at this interval, for footage (0: none)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_simulate)

    p = sub.add_parser("footage", help="film a simulated run as a high-speed camera would",
                       description="Render a run recorded with --frames as a video the "
                                   "tracker reads, with the true path in a JSON sidecar.")
    p.add_argument("run", help="run folder (simulated with --frames)")
    p.add_argument("--out", required=True, help="video to write (.avi)")
    p.add_argument("--px-per-cm", type=float, default=12.0)
    p.add_argument("--pre-impact", type=float, default=0.05, help="free fall shown, s")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_footage)

    p = sub.add_parser("bed", help="prepare (or load from the cache) a settled bed",
                       description="Place grains loosely and settle them under gravity to rest.")
    p.add_argument("--preset", default="paper")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="also write the bed to this NPZ")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_bed)

    p = sub.add_parser("bench", help="time the simulator on the paper bed",
                       description="Run the paper bed with a moving projectile; print one JSON "
                                   "line with ns per particle-step.")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--preset", default="paper")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    p.add_argument("--grains", type=int, default=None,
                   help="resize the bed to about this many grains (tiled or cut), for scaling")
    p.add_argument("--v0", type=float, default=2.38, help="projectile speed, m/s")
    p.set_defaults(func=_bench)
