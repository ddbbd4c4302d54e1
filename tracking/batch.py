"""Several recordings at once: :func:`track_videos`, a pool of worker processes."""

from __future__ import annotations

import os
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from granimpact.errors import InputError
from granimpact.formats import check_out_dir, write_json
from granimpact.validation import whole
from tracking._tracker import check_hints
from tracking.frames import TrackingWarning, open_frames
from tracking.options import TrackOptions, with_overrides
from tracking.result import TrackResult
from tracking.track import recording_rate, track_video


def _worker(path, out, overlay, options):
    """Track one video in a worker; never raises (errors become false results)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TrackingWarning)
            return track_video(path, options, out=out, overlay=overlay)
    except InputError as exc:
        return TrackResult(name=Path(path).stem, ok=False, reason=str(exc),
                           meta={"input_error": True})


def track_videos(paths, options: TrackOptions | None = None, *, out, overlay=False,
                 workers=2, progress=True, **overrides):
    """Track several recordings in parallel and write each one's trajectory into ``out``.

    Parameters
    ----------
    paths : sequence of str or Path
        Camera files, videos or folders of frames.
    options : TrackOptions, optional
        How to track (the same for every recording); see :func:`track_video`.
    out : str or Path
        Output folder; ``manifest.json`` there lists every file written.
    overlay : bool
        Also write each recording's ``<stem>_overlay.avi``.
    workers : int
        Processes to use (at most one per recording).
    progress : bool
        Progress bar over the recordings on stderr (when it is a terminal).
    **overrides
        Fields of :class:`TrackOptions` (``fps=2000``), applied to ``options``.

    Returns
    -------
    list of TrackResult
        In the order of ``paths``; a recording that could not be tracked
        gives a false result whose ``reason`` is the one-line error.

    Raises
    ------
    InputError
        No paths, no ``fps`` for a recording that holds none (the message
        shows its container rate), an ``fps`` that contradicts a camera file's
        own, or bad options; nothing is written then.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     [r.ok for r in track_videos(["sample_data/drop_v238.avi"], fps=1000, out=d,
    ...                                 progress=False)]
    [True]
    """
    opts = with_overrides(options, overrides)  # validated once, before any work
    workers = whole("workers", workers, "Pass how many videos to track at once.", minimum=1)
    paths = [Path(p) for p in paths]
    if not paths:
        raise InputError("no video given; pass one or more videos or folders of frames.")
    for p in paths:
        # the recording rate and the hints are options: missing, contradicting a file's own
        # rate or outside a frame, they stop everything before anything is written (an
        # unreadable file fails on its own below)
        try:
            source = open_frames(p)
        except InputError:
            if len(paths) == 1:
                raise  # the only input cannot be read: nothing to do, nothing written
            continue
        recording_rate(opts.fps, source)
        check_hints(opts, source.shape)
    stems = [p.stem for p in paths]
    if len(set(stems)) != len(stems):
        dup = sorted({s for s in stems if stems.count(s) > 1})
        raise InputError(
            f"two inputs share the name {dup[0]!r}; their outputs would overwrite each other. "
            "Rename one or track them into different --out folders."
        )
    out = check_out_dir(out)
    out.mkdir(parents=True, exist_ok=True)  # (removed again if it stays empty)
    n_workers = max(1, min(workers, len(paths), os.cpu_count() or 1))
    bar = tqdm(total=len(paths), desc="track", unit="video", file=sys.stderr,
               disable=not (progress and sys.stderr.isatty()))
    results = [None] * len(paths)
    try:
        if n_workers == 1:
            for i, p in enumerate(paths):
                results[i] = _worker(p, out, overlay, opts)
                bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=n_workers) as ex:
                futs = {ex.submit(_worker, p, out, overlay, opts): i
                        for i, p in enumerate(paths)}
                for fut in as_completed(futs):
                    results[futs[fut]] = fut.result()
                    bar.update(1)
    finally:
        bar.close()
    if len(paths) == 1 and results[0].meta.get("input_error"):
        # the one input could not be used: a one-line error, and nothing written
        if not any(out.iterdir()):
            out.rmdir()
        raise InputError(results[0].reason)
    manifest = {
        "command": "track",
        "options": {**asdict(opts), "overlay": overlay},
        "videos": [
            {"input": str(p), "name": r.name, "ok": r.ok, "reason": r.reason,
             "files": [Path(f).name for f in r.files], "warnings": r.warnings}
            for p, r in zip(paths, results, strict=False)
        ],
    }
    write_json(out / "manifest.json", manifest)
    return results
