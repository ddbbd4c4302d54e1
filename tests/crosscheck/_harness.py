"""Run the same case in LAMMPS and in the simulator; find or install LAMMPS.

A case is an initial state (``x, y, r, m, vx, vy, omega`` in SI) and a
:class:`Case` (model, gravity, walls, time step, steps, what to record). Both
:func:`run_lammps` and :func:`run_ours` return the same dict: per recorded
step (step 0 included) ``t_s`` and ``x, y, vx, vy, omega, fx, fy, tq`` of
shape (n_rec, n_ids), and the final state ``final_x`` ... ``final_omega``.

LAMMPS lives in its own environment, ``.lammps-venv`` at the repository root
(or ``$GRANIMPACT_LAMMPS_PYTHON``, a Python that imports ``lammps``), and runs
in a subprocess (:mod:`_lammps_runner`), so the project's environment never
loads its MPI library.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
VENV = ROOT / ".lammps-venv"
RUNNER = Path(__file__).resolve().parent / "_lammps_runner.py"
PACKAGE = "lammps[mpi]"

#: The paper's constants (simulate.ContactModel defaults).
K, GAMMA_N, GAMMA_S, MU = 3.2e3, 1e4, 8e3, 0.28
#: The paper's grains.
R_SMALL, R_LARGE = 0.5 * 0.456e-2, 0.5 * 0.635e-2
M_SMALL, M_LARGE = 0.049e-3, 0.097e-3


@dataclass(frozen=True)
class Case:
    """What both codes run: model, box, gravity, stepping and recording."""

    k: float = K
    gamma_n: float = GAMMA_N
    gamma_s: float = GAMMA_S
    mu: float = MU
    g: float = 0.0
    walls: bool = False
    width: float = 0.1
    dt: float = 1e-6
    skin: float = 5e-4
    n_steps: int = 0
    record_every: int = 1
    record_ids: tuple = field(default=(0,))
    projectile: bool = False
    #: "viscous" (the paper; LAMMPS linear_nohistory) or "spring" (Cundall-Strack;
    #: LAMMPS linear_history with kt = kt_ratio * k)
    tangential: str = "viscous"
    kt_ratio: float = 2.0 / 7.0

    def lammps_params(self) -> dict:
        d = asdict(self)
        # LAMMPS' tangential damping is a multiple of the normal one:
        # eta_t = x_gamma_t * eta_n = x_gamma_t * gamma_n * m_eff
        d["x_gamma_t"] = self.gamma_s / self.gamma_n if self.gamma_n > 0 else 0.0
        d["record_ids"] = list(self.record_ids)
        return d


# --------------------------------------------------------------------------
# finding LAMMPS
# --------------------------------------------------------------------------

def _probe(python) -> str | None:
    """None if ``python`` runs LAMMPS with the GRANULAR styles, else the reason."""
    code = (
        f"import sys; sys.path.insert(0, {str(RUNNER.parent)!r}); "
        "import _lammps_runner as r; r._preload_mpi(); "
        "import lammps; l = lammps.lammps(cmdargs=['-log','none','-screen','none']); "
        "miss = [s for s in (('pair','granular'),('fix','wall/gran'),('fix','nve/sphere')) "
        "if not l.has_style(*s)]; print(l.version(), miss)"
    )
    try:
        res = subprocess.run([str(python), "-c", code], capture_output=True, text=True,
                             timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{python} could not run: {exc}"
    if res.returncode != 0:
        tail = (res.stderr.strip().splitlines() or ["no output"])[-1]
        return f"{python} cannot import and start lammps: {tail}"
    if "[]" not in res.stdout:
        return f"LAMMPS at {python} lacks the GRANULAR styles: {res.stdout.strip()}"
    return None


def _install(venv: Path) -> str | None:
    """Create ``venv`` and pip-install LAMMPS into it; None on success, else the reason."""
    t0 = time.perf_counter()
    try:
        if not (venv / "bin" / "python").exists():
            subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True,
                           capture_output=True, text=True, timeout=300)
        res = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet",
                              PACKAGE, "numpy"], capture_output=True, text=True, timeout=1200)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"could not create {venv}: {exc}"
    if res.returncode != 0:
        tail = (res.stderr.strip().splitlines() or ["no output"])[-1]
        return f"`pip install {PACKAGE}` into {venv} failed: {tail}"
    print(f"crosscheck: installed {PACKAGE} into {venv} in "
          f"{time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return None


def find_lammps(*, install: bool = True) -> tuple[str | None, str]:
    """The Python that runs LAMMPS, installing it if missing.

    Returns
    -------
    python : str or None
        Path of the interpreter, or None when LAMMPS is unavailable.
    reason : str
        Why it is unavailable (empty when found).
    """
    env = os.environ.get("GRANIMPACT_LAMMPS_PYTHON")
    if env:
        why = _probe(env)
        return (None, why) if why else (env, "")
    python = VENV / "bin" / "python"
    why = _probe(python) if python.exists() else f"no LAMMPS environment at {VENV}"
    if why is None:
        return str(python), ""
    if not install or os.environ.get("GRANIMPACT_NO_INSTALL"):
        return None, why + " (installing disabled)"
    failed = _install(VENV)
    if failed:
        return None, failed
    why = _probe(python)
    return (None, why) if why else (str(python), "")


# --------------------------------------------------------------------------
# running a case
# --------------------------------------------------------------------------

def _state(state: dict) -> dict:
    n = np.asarray(state["x"]).size
    out = {}
    for key in ("x", "y", "r", "m", "vx", "vy", "omega"):
        a = np.asarray(state.get(key, 0.0), dtype=np.float64)
        out[key] = np.broadcast_to(a, (n,)).copy()
    return out


def run_lammps(python: str, state: dict, case: Case) -> dict:
    """Run ``case`` from ``state`` in LAMMPS (subprocess of ``python``)."""
    s = _state(state)
    with tempfile.TemporaryDirectory() as tmp:
        cpath = Path(tmp) / "case.npz"
        opath = Path(tmp) / "out.npz"
        np.savez(cpath, params=np.array(json.dumps(case.lammps_params())), **s)
        res = subprocess.run([python, str(RUNNER), str(cpath), str(opath)],
                             capture_output=True, text=True, timeout=600)
        if res.returncode != 0:
            raise RuntimeError(f"LAMMPS run failed:\n{res.stdout[-2000:]}\n{res.stderr[-4000:]}")
        with np.load(opath, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}


def run_ours(state: dict, case: Case, *, damping: str = "symmetric") -> dict:
    """Run ``case`` from ``state`` in :class:`simulate.Simulation`."""
    from simulate import ContactModel, Simulation

    s = _state(state)
    model = ContactModel(k_N_per_m=case.k, gamma_n_per_s=case.gamma_n,
                         gamma_s_per_s=case.gamma_s, mu=case.mu, damping=damping,
                         tangential=case.tangential, kt_ratio=case.kt_ratio)
    sim = Simulation(s["x"], s["y"], s["r"], s["m"], vx=s["vx"], vy=s["vy"], omega=s["omega"],
                     width_m=case.width, model=model, g_m_s2=case.g, dt_s=case.dt,
                     skin_m=case.skin, walls=case.walls, projectile=case.projectile)
    ids = np.asarray(case.record_ids, dtype=np.int64)
    cols = {c: [] for c in ("x", "y", "vx", "vy", "omega", "fx", "fy", "tq")}
    t = []

    def record():
        t.append(sim.t_s)
        for c, a in (("x", sim.x), ("y", sim.y), ("vx", sim.vx), ("vy", sim.vy),
                     ("omega", sim.omega), ("fx", sim.fx), ("fy", sim.fy), ("tq", sim.tq)):
            cols[c].append(a[ids].copy())

    record()
    done = 0
    while done < case.n_steps:
        chunk = min(case.record_every, case.n_steps - done)
        sim.advance(chunk)
        done += chunk
        if done % case.record_every == 0:
            record()
    out = {c: np.array(v) for c, v in cols.items()}
    out["t_s"] = np.array(t)
    out.update(final_x=sim.x.copy(), final_y=sim.y.copy(), final_vx=sim.vx.copy(),
               final_vy=sim.vy.copy(), final_omega=sim.omega.copy(), sim=sim)
    return out


# --------------------------------------------------------------------------
# the two readings of the contact point, for a few bodies
# --------------------------------------------------------------------------

#: Where the tangential law takes its lever arms.
#: "contact": r - delta/2 for the surface velocity and the torque, pairs and
#: walls (simulate). "lammps": pair_style granular takes r for the surface
#: velocity and r - delta/2 for the torque; fix wall/gran takes r for both.
READINGS = ("contact", "lammps")


def _contact_forces(x, y, vx, vy, w, r, m, case: Case, reading: str):
    from simulate.contact import pair_force

    n = x.size
    fx = np.zeros(n)
    fy = -m * case.g
    tq = np.zeros(n)
    args = (case.k, case.gamma_n, case.gamma_s, case.mu, True)
    for i in range(n):
        for j in range(i + 1, n):
            dx, dy = x[j] - x[i], y[j] - y[i]
            d = float(np.hypot(dx, dy))
            delta = r[i] + r[j] - d
            if delta <= 0:
                continue
            wi, wj = w[i], w[j]
            if reading == "lammps":  # surface velocity with the full radii
                wi = wi * r[i] / (r[i] - 0.5 * delta)
                wj = wj * r[j] / (r[j] - 0.5 * delta)
            mr = m[i] * m[j] / (m[i] + m[j])
            f = pair_force(dx, dy, vx[i] - vx[j], vy[i] - vy[j], wi, r[i], wj, r[j], mr, *args)
            fx[i] += f[0]
            fy[i] += f[1]
            fx[j] -= f[0]
            fy[j] -= f[1]
            tq[i] += f[4] * f[3]
            tq[j] += f[5] * f[3]
        if case.walls:
            for dx, dy in ((-x[i], 0.0), (case.width - x[i], 0.0), (0.0, -y[i])):
                delta = r[i] - float(np.hypot(dx, dy))
                if delta <= 0:
                    continue
                la = r[i] - 0.5 * delta
                wi = w[i] * r[i] / la if reading == "lammps" else w[i]
                f = pair_force(dx, dy, vx[i], vy[i], wi, r[i], 0.0, 0.0, m[i], *args)
                fx[i] += f[0]
                fy[i] += f[1]
                tq[i] += (r[i] if reading == "lammps" else f[4]) * f[3]
    return fx, fy, tq


def run_reference(state: dict, case: Case, reading: str) -> dict:
    """Velocity Verlet in plain Python over all pairs, in one reading of the law.

    The same scheme as both codes (kick, drift, forces with the half-step
    velocity, kick), so it differs from either only by round-off when its
    reading is theirs. For a handful of bodies.
    """
    if reading not in READINGS:
        raise ValueError(reading)
    s = _state(state)
    x, y, vx, vy, w, r, m = (s[k].copy() for k in ("x", "y", "vx", "vy", "omega", "r", "m"))
    inv_i = 2.0 / (m * r**2)
    fx, fy, tq = _contact_forces(x, y, vx, vy, w, r, m, case, reading)
    h, dt = 0.5 * case.dt, case.dt
    ids = np.asarray(case.record_ids, dtype=np.int64)
    rec = {c: [] for c in ("x", "y", "vx", "vy", "omega", "fx", "fy", "tq")}
    t = []

    def record(step):
        t.append(step * dt)
        for c, a in zip(rec, (x, y, vx, vy, w, fx, fy, tq)):
            rec[c].append(a[ids].copy())

    record(0)
    for step in range(1, case.n_steps + 1):
        vx += h * fx / m
        vy += h * fy / m
        w += h * tq * inv_i
        x += dt * vx
        y += dt * vy
        fx, fy, tq = _contact_forces(x, y, vx, vy, w, r, m, case, reading)
        vx += h * fx / m
        vy += h * fy / m
        w += h * tq * inv_i
        if step % case.record_every == 0:
            record(step)
    out = {c: np.array(v) for c, v in rec.items()}
    out["t_s"] = np.array(t)
    out.update(final_x=x, final_y=y, final_vx=vx, final_vy=vy, final_omega=w)
    return out


# --------------------------------------------------------------------------
# measures and the summary the tier prints
# --------------------------------------------------------------------------

#: Rows (case, quantity, LAMMPS, simulator, note) printed at the end of the run.
SUMMARY: list[tuple] = []


def max_gap(a: dict, b: dict, keys=("x", "y", "vx", "vy", "omega"), scale=None) -> dict:
    """Largest |a - b| over the record per quantity, over ``scale[key]`` when given."""
    out = {}
    for k in keys:
        g = float(np.abs(np.asarray(a[k]) - np.asarray(b[k])).max())
        out[k] = g / scale[k] if scale else g
    return out


def collision_measures(rec: dict, ra: float, rb: float, dt: float) -> dict:
    """Restitution, contact time and spins of a two-disk collision recorded every step.

    ``e_n`` is the ratio of the normal relative speeds just after and just
    before the contact (normal along the line of centres at those steps),
    ``t_c`` the number of steps in contact times ``dt``.
    """
    dx = rec["x"][:, 1] - rec["x"][:, 0]
    dy = rec["y"][:, 1] - rec["y"][:, 0]
    d = np.hypot(dx, dy)
    touch = np.flatnonzero(d < ra + rb)
    if touch.size == 0 or touch[-1] + 1 >= d.size:
        raise AssertionError("no complete contact in the record")
    k1, k2 = touch[0], touch[-1]

    def vn(k):
        return ((rec["vx"][k, 0] - rec["vx"][k, 1]) * dx[k]
                + (rec["vy"][k, 0] - rec["vy"][k, 1]) * dy[k]) / d[k]

    def vt(k):  # tangential slip of the surfaces (full radii: the contact has ended)
        tx, ty = -dy[k] / d[k], dx[k] / d[k]
        return ((rec["vx"][k, 0] - rec["vx"][k, 1]) * tx + (rec["vy"][k, 0] - rec["vy"][k, 1]) * ty
                + rec["omega"][k, 0] * ra + rec["omega"][k, 1] * rb)

    return {"e_n": -vn(k2 + 1) / vn(k1 - 1), "t_c": (k2 - k1 + 1) * dt,
            "vt_in": vt(k1 - 1), "vt_out": vt(k2 + 1),
            "omega_a": float(rec["omega"][-1, 0]), "omega_b": float(rec["omega"][-1, 1])}
