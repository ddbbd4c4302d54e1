"""Atomic writes and JSON: nothing half-written is ever left under a final name.

Every writer in the toolkit writes to a temporary name in the destination
folder, then renames it into place (``os.replace`` is atomic on one file
system). A failure part-way leaves the old file, or no file, never a torn one.
JSON is written strict: numpy scalars and arrays become plain numbers and
lists, paths strings, and NaN or infinities ``null``.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from granimpact.errors import InputError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _unwritable(path: Path, exc: OSError) -> InputError:
    where = exc.filename or path.parent
    return InputError(f"{path} cannot be written: {where}: {exc.strerror}; choose a folder "
                      "you can write to.")


def check_out_file(out) -> Path:
    """Refuse an output file whose folder cannot be made or written, before any work.

    Raises
    ------
    InputError
        If the nearest existing parent of ``out`` is a file or cannot hold a new entry.
    """
    out = Path(out)
    _probe(out, out.parent)
    return out


def _probe(out: Path, parent: Path) -> None:
    """Refuse ``out`` unless its nearest existing parent is a folder a folder can be made in
    (root passes ``os.access`` where the system refuses)."""
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"--out {out}: {parent} is a file, so the folder cannot be made.")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"--out {out}: {parent} is not writable; choose another folder.")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".granimpact-probe-", dir=parent))
    except OSError as exc:
        raise InputError(f"--out {out}: nothing can be written in {parent} ({exc.strerror}); "
                         "choose another folder.") from None


@contextlib.contextmanager
def atomic_path(path, *, suffix=None):
    """Yield a temporary path beside ``path``; rename it to ``path`` on success.

    Parameters
    ----------
    path : str or Path
        Final destination.
    suffix : str, optional
        Suffix of the temporary name (some writers choose the format by it);
        defaults to the suffix of ``path``.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{path.stem}.", suffix=path.suffix if suffix is None else suffix,
            dir=path.parent,
        )
    except OSError as exc:
        raise _unwritable(path, exc) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def to_jsonable(obj):
    """``obj`` in plain JSON types: the one converter every JSON file goes through.

    Dicts (keys as strings), lists and tuples are converted item by item;
    numpy arrays become lists, numpy scalars Python numbers, paths strings,
    and NaN or infinite floats ``None`` (strict JSON has no NaN).

    Examples
    --------
    >>> to_jsonable({"a": np.float64(1.5), "b": np.array([1, 2]), 3: float("nan")})
    {'a': 1.5, 'b': [1, 2], '3': None}
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json(path, obj) -> Path:
    """Write ``obj`` (through :func:`to_jsonable`) as indented JSON to ``path``, atomically."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n")
    return path


@contextlib.contextmanager
def atomic_dir(path):
    """Yield a temporary folder beside ``path``; move it to ``path`` on success.

    An existing folder at ``path`` is replaced only once the new one is
    complete; on failure the temporary folder is removed and ``path`` is left
    as it was.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    except OSError as exc:
        raise _unwritable(path, exc) from None
    os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700; give the usual mode
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if path.exists():
        old = path.with_name(f".{path.name}.old-{os.getpid()}")
        os.replace(path, old)
    os.replace(tmp, path)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def check_out_dir(out) -> Path:
    """Refuse an output folder that is a file or cannot be written, before any work.

    Raises
    ------
    InputError
        If ``out`` is an existing file, or its nearest existing parent is not a
        writable folder.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file; give a folder (it would hold several files).")
    _probe(out, out)
    return out
