"""A comparison for other tools: MATLAB (``.mat``) and spreadsheets (``.xlsx``).

``runs.csv`` and ``summary.json`` are always written; :func:`export` adds
the same numbers, and every run's trajectory, in the formats other programs
read natively. Each is written by the maintained library for it:
:func:`scipy.io.savemat` (MATLAB 5 format, no pickling) and pandas with
openpyxl (``pip install openpyxl``, the ``export`` extra). HDF5 is not
offered: it would add h5py for what NPZ, CSV and the ``.mat`` file already
hold.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from granimpact.errors import InputError
from granimpact.formats import atomic_path

FORMATS = ("mat", "xlsx")
"""The formats :func:`export` writes, by name."""


def export(comp, out, formats=("mat",)) -> list[Path]:
    """Write the comparison's table and trajectories as ``OUT/results.<format>``.

    Parameters
    ----------
    comp : compare.Comparison
    out : str or Path
        The output folder.
    formats : sequence of {"mat", "xlsx"}

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    InputError
        An unknown format, or ``xlsx`` without openpyxl installed.

    Notes
    -----
    The ``.mat`` file holds ``runs`` (a struct of the columns of
    ``runs.csv``, one element per run), ``alpha_by_source`` and, per run,
    ``traj_<name>`` with the trajectory's columns (SI units, as the CSV).
    The workbook holds a sheet ``runs``, a sheet ``alpha`` and one sheet per
    run's trajectory.
    """
    formats = tuple(formats)
    for f in formats:
        if f not in FORMATS:
            raise InputError(f"unknown export format {f!r}; choose from {', '.join(FORMATS)}.")
    out = Path(out)
    table = comp.table()
    alpha = _alpha_rows(comp)
    written = []
    if "mat" in formats:
        from scipy.io import savemat

        content = {"runs": {c: _column(table[c]) for c in table.columns},
                   "alpha_by_source": {s: {k: np.nan if v is None else v for k, v in a.items()
                                           if k != "source"} for s, a in alpha.items()}}
        for r in comp.runs:
            d = r.run.trajectory.data.select_dtypes("number")
            content[_name("traj_" + r.name)] = {c: d[c].to_numpy(float) for c in d.columns}
        path = out / "results.mat"
        with atomic_path(path) as tmp:
            savemat(tmp, content, do_compression=True, oned_as="column")
        written.append(path)
    if "xlsx" in formats:
        try:
            import openpyxl  # noqa: F401
        except ImportError:
            raise InputError("--export xlsx needs openpyxl: pip install openpyxl (or the "
                             "toolkit's 'export' extra), or export mat.") from None
        import pandas as pd

        path = out / "results.xlsx"
        with atomic_path(path) as tmp:
            with pd.ExcelWriter(tmp, engine="openpyxl") as xl:
                table.to_excel(xl, sheet_name="runs", index=False)
                pd.DataFrame(alpha.values()).to_excel(xl, sheet_name="alpha", index=False)
                used = {"runs", "alpha"}
                for r in comp.runs:
                    sheet = _sheet(r.name, used)
                    r.run.trajectory.data.to_excel(xl, sheet_name=sheet, index=False)
        written.append(path)
    return written


def _alpha_rows(comp) -> dict:
    rows = {}
    for src, f in comp.alpha_by_source.items():
        rows[src] = {"source": src, "alpha_s_per_cm": f.get("alpha_s_per_cm"),
                     "alpha_err_s_per_cm": f.err("alpha_s_per_cm"),
                     "t_stop_s": f.get("t_stop_s"), "t_stop_err_s": f.err("t_stop_s"),
                     "runs": f.n, "reason": f.reason}
    return rows


def _column(series):
    if series.dtype.kind in "fiub":
        return series.to_numpy(float)
    return np.array([str(v) for v in series], dtype=object)


def _name(text: str) -> str:
    """A MATLAB variable name: letters, digits and underscores, at most 63 characters."""
    name = re.sub(r"\W", "_", text)
    return name[:63]


def _sheet(text: str, used: set) -> str:
    """An Excel sheet name (at most 31 characters, none of []:*?/\\), unique in ``used``."""
    base = re.sub(r"[\[\]:*?/\\]", "_", text)[:28] or "run"
    name, k = base, 1
    while name in used:
        k += 1
        name = f"{base[:27]}~{k}"
    used.add(name)
    return name
