"""A quick look: y(t), v(t) and a(t) of trajectories and runs, in one figure.

:func:`plot_trajectories` is the ``granimpact plot`` command: no fits, just
the data, on the common clock (t = 0 where the projectile's bottom reaches
the mean surface, :func:`compare.on_surface_clock`), in the paper's units.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import colormaps

from compare._runs import load_inputs
from compare.figures import STYLE, _new
from granimpact.errors import InputError
from granimpact.formats import atomic_path, check_out_file

#: The formats :func:`plot_trajectories` writes, by the suffix of ``out``.
SUFFIXES = (".png", ".pdf", ".svg")


def plot_trajectories(inputs, *, out, overwrite: bool = False, units: str | None = None,
                      v0_m_s=None) -> Path:
    """Draw y(t), v(t) and a(t) of each input into one image.

    Parameters
    ----------
    inputs : sequence of str or Path
        Trajectory CSVs (with their sidecars), simulation run folders and a
        lab's own tables of depths (:func:`granimpact.kinematics.read_measurement`).
    out : str or Path
        The image to write: ``.png``, ``.pdf`` or ``.svg``.
    overwrite : bool
        Replace an existing file at ``out`` (refused otherwise).
    units : str, optional
        Units of the own tables' bare ``t, y`` columns, like ``"cm,ms"``.
    v0_m_s : float or sequence of float, optional
        Impact speed of the own tables without one (as :func:`compare.analysis.analyse`).

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    InputError
        An input that cannot be read, or an ``out`` that is a folder, exists
        (without ``overwrite``) or has another suffix.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from compare._synthetic import write_synthetic_trajectory
    >>> tmp = pathlib.Path(tempfile.mkdtemp())
    >>> csv = write_synthetic_trajectory(tmp / "drop", 2.38, rate_hz=1000)
    >>> plot_trajectories([csv], out=tmp / "drop.png").name
    'drop.png'
    """
    out = Path(out)
    if out.suffix.lower() not in SUFFIXES:
        raise InputError(f"--out {out} must end in {', '.join(SUFFIXES)}: the image to write.")
    if out.is_dir():
        raise InputError(f"--out {out} is a folder; name the image to write, like "
                         f"{out / 'trajectories.png'}.")
    if out.exists() and not overwrite:
        raise InputError(f"--out {out} exists; pass --overwrite to replace it, or another name.")
    check_out_file(out)
    runs = load_inputs(inputs, units=units, v0_m_s=v0_m_s)
    with matplotlib.rc_context(STYLE):
        fig = _new(7.0, 7.5)
        axes = fig.subplots(3, 1, sharex=True)
        colors = colormaps["viridis"](np.linspace(0, 0.9, len(runs)))
        for run, color in zip(runs, colors, strict=True):
            d = run.trajectory.data
            t = d["t_s"].to_numpy()
            style = {"marker": "o", "ms": 2, "ls": "none"} if run.source == "tracking" else {
                "lw": 1.0}
            label = f"{run.name} ({run.source}, v0 = {run.v0_m_s * 100:.0f} cm/s)"
            for ax, col, scale in zip(axes, ("y_m", "v_m_s", "a_m_s2"), (100, 100, 1),
                                      strict=True):
                ax.plot(t, d[col].to_numpy() * scale, color=color, label=label, **style)
        axes[0].invert_yaxis()
        axes[0].set_ylabel("y (cm)")
        axes[1].set_ylabel("v (cm/s)")
        axes[2].set_ylabel("a (m/s$^2$), downward")
        axes[2].set_xlabel("t (s), 0 where the bottom reaches the mean surface")
        for ax in axes[:2]:
            ax.tick_params(labelbottom=False)
        axes[0].legend(loc="upper right")
        with atomic_path(out) as tmp:
            fig.savefig(tmp, format=out.suffix.lower()[1:])
    return out
