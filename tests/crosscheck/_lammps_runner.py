"""Run one cross-check case in LAMMPS: state and model in, trajectory out.

This script runs under the Python of the LAMMPS environment (``.lammps-venv``),
not the project's: it imports only numpy and lammps. Usage::

    python _lammps_runner.py CASE.npz OUT.npz

``CASE.npz`` holds the initial state (``x, y, r, m, vx, vy, omega``, SI) and
a JSON string ``params`` with ``k, gamma_n, x_gamma_t, mu, g, width, walls,
dt, skin, n_steps, record_every, record_ids`` (0-based body indices to
record). ``OUT.npz`` gets, per recorded step (step 0 included), ``t_s`` and
``x, y, vx, vy, omega, fx, fy, tq`` of shape (n_rec, len(record_ids)), the
final state of every body (``final_*``), the per-atom mass LAMMPS used
(``rmass``) and the mass the data file's density gave (``rmass_from_density``),
and the LAMMPS version.

The model is the paper's law as LAMMPS reads it::

    pair_style granular
    pair_coeff * * hooke K GAMMA_N damping mass_velocity &
                   tangential linear_nohistory X_GAMMA_T MU
    fix wall/gran granular (same model) xplane 0 W, yplane 0 NULL
    fix nve/sphere disc, fix enforce2d, atom_style sphere, dimension 2
"""

from __future__ import annotations

import ctypes
import json
import os
import sys
import tempfile
from importlib import metadata

import numpy as np


def _preload_mpi():
    """Load the MPI library of the ``mpich`` wheel so that liblammps finds it."""
    try:
        files = [p for p in metadata.files("mpich") if "libmpi.so" in str(p)]
    except metadata.PackageNotFoundError:
        return
    for p in files:
        if str(p).endswith("libmpi.so.12"):
            ctypes.CDLL(str(p.locate()), mode=ctypes.RTLD_GLOBAL)
            return


def _write_data(path, s, box):
    """LAMMPS data file, atom_style sphere: id type diameter density x y z."""
    n = s["x"].size
    s = {k: [float(v) for v in a] for k, a in s.items()}
    # read_data sets mass = density * (4/3) pi r^3, the sphere's volume, even
    # with `dimension 2`: the density that gives m is m / ((4/3) pi r^3). The
    # masses are then overwritten exactly (scatter_atoms) all the same.
    dens = [m / (4.0 / 3.0 * np.pi * r**3) for m, r in zip(s["m"], s["r"])]
    lines = ["granimpact cross-check", "", f"{n} atoms", "1 atom types", "",
             f"{box[0]:.17g} {box[1]:.17g} xlo xhi", f"{box[2]:.17g} {box[3]:.17g} ylo yhi",
             "-0.5 0.5 zlo zhi", "", "Atoms # sphere", ""]
    x, y, r, vx, vy, w = (s[k] for k in ("x", "y", "r", "vx", "vy", "omega"))
    for i in range(n):
        lines.append(f"{i + 1} 1 {2 * r[i]!r} {dens[i]!r} {x[i]!r} {y[i]!r} 0.0")
    lines += ["", "Velocities", ""]
    for i in range(n):
        lines.append(f"{i + 1} {vx[i]!r} {vy[i]!r} 0.0 0.0 0.0 {w[i]!r}")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def _read_dump(path, n_rec_ids):
    """Frames of a ``dump custom`` sorted by id: (steps, array (frames, ids, cols))."""
    steps, frames = [], []
    with open(path) as fh:
        lines = fh.read().splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            steps.append(int(lines[i + 1]))
            i += 2
        elif lines[i].startswith("ITEM: NUMBER OF ATOMS"):
            na = int(lines[i + 1])
            i += 2
        elif lines[i].startswith("ITEM: ATOMS"):
            rows = np.array([[float(v) for v in ln.split()] for ln in lines[i + 1:i + 1 + na]])
            frames.append(rows)
            i += 1 + na
        else:
            i += 1
    arr = np.array(frames)
    if arr.shape[1] != n_rec_ids:
        raise RuntimeError(f"dump has {arr.shape[1]} atoms, expected {n_rec_ids}")
    return np.array(steps), arr


def run_case(case_path, out_path):
    _preload_mpi()
    import lammps

    with np.load(case_path, allow_pickle=False) as z:
        s = {k: np.asarray(z[k], dtype=np.float64) for k in
             ("x", "y", "r", "m", "vx", "vy", "omega")}
        p = json.loads(str(z["params"]))
    n = s["x"].size
    rmax = float(s["r"].max())
    if p.get("tangential", "viscous") == "spring":
        tangential = (f"linear_history {p['kt_ratio'] * p['k']!r} {p['x_gamma_t']!r} "
                      f"{p['mu']!r}")
    else:
        tangential = f"linear_nohistory {p['x_gamma_t']!r} {p['mu']!r}"
    model = f"hooke {p['k']!r} {p['gamma_n']!r} damping mass_velocity tangential {tangential}"
    m = 4 * rmax + p["skin"]
    box = (min(float((s["x"] - s["r"]).min()), 0.0) - m,
           max(float((s["x"] + s["r"]).max()), p["width"] if p["walls"] else -1e300) + m,
           min(float((s["y"] - s["r"]).min()), 0.0) - m, float((s["y"] + s["r"]).max()) + m)
    ids = np.asarray(p["record_ids"], dtype=np.int64) + 1
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "state.data")
        dump = os.path.join(tmp, "rec.dump")
        _write_data(data, s, box)
        lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        multi = rmax > 2.5 * float(s["r"].min())
        cmds = [
            "units si", "dimension 2", "atom_style sphere", "boundary m m p",
            "atom_modify map array sort 0 0.0",
            f"neighbor {p['skin']!r} {'multi' if multi else 'bin'}",
            f"comm_modify vel yes{' mode multi' if multi else ''}",
            f"read_data {data}",
            "neigh_modify delay 0 every 1 check yes",
            "pair_style granular", f"pair_coeff * * {model}",
            "fix integ all nve/sphere disc", "fix flat all enforce2d",
            f"timestep {p['dt']!r}",
        ]
        if p["g"] > 0:
            cmds.append(f"fix grav all gravity {p['g']!r} vector 0 -1 0")
        if p["walls"]:
            cmds += [f"fix wx all wall/gran granular {model} xplane 0.0 {p['width']!r}",
                     f"fix wy all wall/gran granular {model} yplane 0.0 NULL"]
        lmp.commands_list(cmds)
        rmass_density = np.array(lmp.numpy.extract_atom("rmass")[:n], copy=True)
        tag = np.array(lmp.numpy.extract_atom("id")[:n], copy=True)
        rmass_density = rmass_density[np.argsort(tag)]
        # exact masses: scatter by id (atom map), then check
        buf = (ctypes.c_double * n)(*s["m"])
        lmp.scatter_atoms("rmass", 1, 1, buf)
        lmp.commands_list([
            "group rec id " + " ".join(str(i) for i in ids),
            f"dump rec rec custom {int(p['record_every'])} {dump} id x y vx vy omegaz fx fy tqz",
            "dump_modify rec sort id format float %.17g",
            f"run {int(p['n_steps'])}",
        ])
        steps, frames = _read_dump(dump, ids.size)

        def gather(name, count):
            a = np.array(lmp.gather_atoms(name, 1, count)).reshape(n, count)
            return a

        xg = gather("x", 3)
        vg = gather("v", 3)
        wg = gather("omega", 3)
        rm = gather("rmass", 1)[:, 0]
        version = lmp.version()
        lmp.close()
    cols = ("x", "y", "vx", "vy", "omega", "fx", "fy", "tq")
    out = {c: frames[:, :, k + 1] for k, c in enumerate(cols)}
    out["t_s"] = steps * p["dt"]
    out.update(final_x=xg[:, 0], final_y=xg[:, 1], final_vx=vg[:, 0], final_vy=vg[:, 1],
               final_omega=wg[:, 2], rmass=rm, rmass_from_density=rmass_density,
               version=np.array(version))
    np.savez(out_path, **out)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit("usage: _lammps_runner.py CASE.npz OUT.npz")
    run_case(sys.argv[1], sys.argv[2])
