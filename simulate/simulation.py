"""A system of disks in an open box, advanced by the numba kernels.

:class:`Simulation` is the driver of the three layers: the scalar contact law
(:mod:`simulate.contact`), the kernels that apply it over neighbour lists
(:mod:`simulate._kernels`), and this class, which validates, allocates, keeps
the lists and the state, and records.
"""

from __future__ import annotations

import contextlib
import math
import warnings

import numpy as np

from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError
from simulate import _kernels as K
from simulate.config import ContactModel

#: Columns of the projectile record returned by :meth:`Simulation.advance`.
RECORD_COLUMNS = ("x_m", "y_m", "vx_m_s", "vy_m_s", "Fx_N", "Fy_N", "n_contacts")

#: Below this many bodies a step is too short to share between threads: the
#: kernels then run on one (results are identical whatever the thread count).
PARALLEL_MIN_BODIES = 3000

#: Columns of one projectile contact, :meth:`Simulation.advance`.
CONTACT_COLUMNS = ("grain", "fx_N", "fy_N", "fn_N", "ft_N", "x_m", "y_m")


def _array(name, value, n=None):
    """``value`` as a float64 copy of shape ``(n,)`` (a scalar is broadcast), all finite;
    with ``n=None`` any non-empty 1-D array."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"`{name}` must be an array of numbers, got {value!r}.") from None
    if n is None:
        if a.ndim != 1 or a.size == 0:
            raise InputError(f"`{name}` must be a non-empty 1-D array, got shape {a.shape}.")
    else:
        if a.ndim == 0:
            a = np.full(n, float(a))
        if a.shape != (n,):
            raise InputError(f"`{name}` must have shape ({n},), got {a.shape}.")
    if not np.all(np.isfinite(a)):
        bad = int(np.flatnonzero(~np.isfinite(a))[0])
        raise InputError(f"`{name}` is not finite at body {bad} ({a[bad]}); check the input.")
    return a.copy()


class Simulation:
    """Disks (grains and at most one projectile) under gravity in an open box.

    Parameters
    ----------
    x, y : array_like, shape (n,)
        Centres, m; x from the left wall, y up from the floor.
    r, m : array_like, shape (n,)
        Radii (m) and masses (kg). Moment of inertia is m r^2 / 2.
    vx, vy, omega : array_like, shape (n,), optional
        Velocities (m/s) and spins (rad/s, counter-clockwise); zero if omitted.
    width_m : float
        Inner width of the box, m (walls at x = 0 and x = width_m, floor at y = 0).
    model : ContactModel
        The contact law.
    g_m_s2 : float
        Gravity, m/s^2, pointing to -y.
    dt_s : float
        Time step, s; must be below :meth:`ContactModel.stable_dt_s`.
    skin_m : float
        Neighbour-list skin, m.
    walls : bool
        Whether the walls and floor exist (off for free collisions).
    projectile : bool
        The last body is the projectile: its contacts are recorded, its
        neighbour list kept apart.
    t0_s : float
        Time of the initial state, s.
    drag_per_s : float
        Background drag ``-m drag v`` on the grains, 1/s: the air of a
        fluidized bed during preparation; 0 (none) in a run.

    Notes
    -----
    Velocity Verlet: ``v += dt/2 F/m; x += dt v; F = F(x, v); v += dt/2 F/m``.
    The velocity-dependent forces see the half-step velocity, as in LAMMPS.

    Examples
    --------
    A small grain dropped 1 mm onto the floor comes to rest on it, its
    weight held by an overlap of m g / k:

    >>> from granimpact import constants as C
    >>> r, m = C.D_SMALL_M / 2, C.M_SMALL_KG
    >>> sim = Simulation([0.01], [r + 1e-3], [r], [m], width_m=0.02)
    >>> _ = sim.advance(60_000)                  # 60 ms at the paper's 1 us: a few bounces
    >>> overlap_um = float(r - sim.y[0]) * 1e6
    >>> round(overlap_um, 4), round(m * C.G_M_S2 / C.K_N_PER_M * 1e6, 4)
    (0.1502, 0.1502)
    """

    def __init__(self, x, y, r, m, *, vx=None, vy=None, omega=None, width_m,
                 model: ContactModel | None = None, g_m_s2=C.G_M_S2, dt_s=C.DT_S,
                 skin_m=C.SKIN_M, walls=True, projectile=False, t0_s=0.0, drag_per_s=0.0):
        self.x = _array("x", x)
        n = self.x.size
        self.y = _array("y", y, n)
        self.r = _array("r", r, n)
        self.m = _array("m", m, n)
        self.vx = _array("vx", 0.0 if vx is None else vx, n)
        self.vy = _array("vy", 0.0 if vy is None else vy, n)
        self.omega = _array("omega", 0.0 if omega is None else omega, n)
        if np.any(self.r <= 0):
            i = int(np.argmin(self.r))
            raise InputError(f"radius of body {i} must be > 0, got {self.r[i]:g} m.")
        if np.any(self.m <= 0):
            i = int(np.argmin(self.m))
            raise InputError(f"mass of body {i} must be > 0, got {self.m[i]:g} kg.")
        self.model = model if model is not None else ContactModel()
        if not isinstance(self.model, ContactModel):
            raise InputError(
                f"`model` must be a simulate.ContactModel, got {type(model).__name__}.")
        self.width_m = V.positive("width_m", width_m, "Give the box's inner width in m.")
        self.g_m_s2 = V.number("g_m_s2", g_m_s2, "Give gravity in m/s^2, or 0 for none.")
        self.drag_per_s = V.positive("drag_per_s", drag_per_s, "Use 0 for no background drag.",
                                     allow_zero=True)
        self.walls = bool(walls)
        self.skin_m = V.positive("skin_m", skin_m,
                                 f"{C.SKIN_M:g} m suits the paper's bed.")
        self.dt_s = check_dt(dt_s, self.model, float(self.m.min()))
        self.has_projectile = bool(projectile)
        self.n_grains = n - 1 if self.has_projectile else n
        self.ip = n - 1 if self.has_projectile else -1
        if self.walls:
            out = (self.x - self.r < -self.r) | (self.x + self.r > self.width_m + self.r) | (
                self.y < 0)
            if np.any(out):
                i = int(np.flatnonzero(out)[0])
                raise InputError(
                    f"body {i} at ({self.x[i]:.4g}, {self.y[i]:.4g}) m lies outside the box "
                    f"0 <= x <= {self.width_m:.4g} m, y >= 0; move it inside."
                )
        self.inv_m = 1.0 / self.m
        self.inv_i = 2.0 / (self.m * self.r**2)
        self.fx = np.zeros(n)
        self.fy = np.zeros(n)
        self.tq = np.zeros(n)
        self.step = 0
        self.t0_s = V.number("t0_s", t0_s, "Give the time of the initial state in s.")
        self.stats = np.zeros(3, np.int64)  # grain rebuilds, projectile rebuilds, reallocations
        self._xref = np.empty(self.n_grains)
        self._yref = np.empty(self.n_grains)
        self._pref = np.empty(2)
        self._refs = (self._xref, self._yref, self._pref)
        self._F = (self.fx, self.fy, self.tq)
        ng = self.n_grains
        cap = 3 * ng + 8
        # grain lists: scratch, cnt, pstart, pj, mstart, mlist, pslot, the partner slots
        # spx, spy, spt, the tangential springs ph (read only with
        # ContactModel(tangential="spring")) and each slot's grain sown
        self._L = (np.empty((ng, 8), np.int64), np.zeros(ng, np.int64),
                   np.zeros(ng + 1, np.int64), np.empty(cap, np.int64),
                   np.zeros(ng + 1, np.int64), np.empty(cap, np.int64),
                   np.empty(cap, np.int64), np.empty(cap), np.empty(cap), np.empty(cap),
                   np.zeros(cap), np.empty(cap, np.int64))
        # projectile list: qj, qidx, qfx, qfy, qtb, springs qh
        self._Q = (np.empty(64, np.int64), np.full(max(ng, 1), -1, np.int64),
                   np.empty(64), np.empty(64), np.empty(64), np.zeros(64))
        self._nq = 0
        # springs of the contacts with the left wall, right wall and floor, per body
        self._wh = np.zeros((n, 3))
        self._rebuild()
        self._forces()

    # ------------------------------------------------------------------ state
    @property
    def n(self) -> int:
        """Number of bodies."""
        return self.x.size

    @property
    def t_s(self) -> float:
        """Time of the current state, s."""
        return self.t0_s + self.step * self.dt_s

    # the kernels' tuples (simulate._kernels): bodies, forces, list references,
    # the box and the contact law
    def _bodies(self):
        return (self.x, self.y, self.vx, self.vy, self.omega, self.r, self.m, self.inv_m,
                self.inv_i)

    def _law(self):
        md = self.model
        return (md.k_N_per_m, md.gamma_n_per_s, md.gamma_s_per_s, md.mu, md.symmetric,
                md.kt_N_per_m)

    def _box(self):
        return (self.width_m, self.walls, self.g_m_s2, self.drag_per_s)

    def _rebuild(self):
        n, kt, refs = self.n_grains, self.model.kt_N_per_m, self._refs
        self._L = K._rebuild(self._bodies(), n, self.skin_m, self._L, refs, self.stats, kt)
        if self.ip >= 0:
            self._nq, self._Q = K._rebuild_projectile(self._bodies(), n, self.ip, self.skin_m,
                                                      self._Q, self._nq, refs, self.stats, kt)

    def _forces(self):
        """Forces of the current state into fx, fy, tq (no motion, springs kept)."""
        pc = np.empty((1, 1, 7))
        return K.step_forces(self._bodies(), self.n_grains, self.ip, self._L, self._Q,
                             self._nq, self._box(), self._law(), 0.0, self._wh, self._F,
                             0.0, 0.0, self._refs, 1.0, pc, -1)

    # -------------------------------------------------------------- advancing
    def advance(self, n_steps: int, *, record_every: int = 0, record_contacts: bool = False,
                record_phase: int = 0):
        """Advance ``n_steps`` time steps.

        Parameters
        ----------
        n_steps : int
            Steps to take.
        record_every : int
            Record the projectile every this many global steps (0: never).
        record_contacts : bool
            Also record every grain-projectile contact at those steps.
        record_phase : int
            Record at the steps ``s`` with ``s % record_every == record_phase``.

        Returns
        -------
        dict
            ``t_s`` (record times), ``rec`` (n_rec, 7) with
            :data:`RECORD_COLUMNS`, and with ``record_contacts`` ``contacts``:
            a list of (n_c, 7) arrays with :data:`CONTACT_COLUMNS`.
        """
        n_steps = V.whole("n_steps", n_steps, minimum=0)
        record_every = V.whole("record_every", record_every, "Use 0 to record nothing.",
                               minimum=0)
        record_phase = V.whole("record_phase", record_phase)
        s0 = self.step
        offset = 0
        if record_every > 0 and self.ip >= 0:
            offset = (-record_phase) % record_every
            first = ((s0 + offset) // record_every + 1) * record_every - offset
            steps = np.arange(first, s0 + n_steps + 1, record_every)
        else:
            steps = np.empty(0, np.int64)
            record_every = 0
        n_rec = max(len(steps), 1)
        rec = np.zeros((n_rec, len(RECORD_COLUMNS)))
        pc_on = bool(record_contacts) and len(steps) > 0
        pc_cap = self._max_projectile_contacts() if pc_on else 1
        pc = np.zeros((n_rec if pc_on else 1, pc_cap, 7))
        pc_n = np.zeros(n_rec, np.int64)
        if n_steps:
            recorder = (s0 + offset, record_every, rec, pc_on, pc, pc_n)
            with _threads_for(self.n):
                self._L, self._Q, self._nq = K.advance(
                    self._bodies(), self._F, self.n_grains, self.ip, self._L, self._Q,
                    self._nq, self._refs, self._box(), self._law(), self._wh, self.dt_s,
                    self.skin_m, n_steps, recorder, self.stats)
            self.step += n_steps
        out = {"t_s": self.t0_s + steps * self.dt_s, "rec": rec[: len(steps)]}
        if pc_on:
            if np.any(pc_n[: len(steps)] > pc_cap):
                # more contacts than the buffer: never truncate silently
                raise RuntimeError("projectile contact buffer overflowed; this is a bug")
            out["contacts"] = [pc[i, : pc_n[i]].copy() for i in range(len(steps))]
        return out

    def _max_projectile_contacts(self) -> int:
        # disks of radius >= r_min touching a disk of radius R: at most
        # 2 pi (R + r_min) / (2 r_min) of them fit around it
        rmin = float(self.r[: self.n_grains].min())
        return int(math.pi * (self.r[self.ip] / rmin + 1.0)) + 8

    # ------------------------------------------------------------ observables
    def contacts(self):
        """Every contact of the current state once.

        Returns
        -------
        contacts : ndarray, shape (c, 7)
            Rows (i, j, fn_N, ft_N, x_m, y_m, overlap_m); ``j`` is a grain,
            ``n_grains`` for the projectile, -1/-2/-3 for left wall, right
            wall, floor.
        fsum : ndarray, shape (n_grains,)
            Per grain, the sum of |normal force| of its contacts, N.
        """
        cap = 4 * self.n + 16
        while True:
            out = np.empty((cap, 7))
            fsum = np.zeros(self.n_grains)
            c = K.contact_list(self._bodies(), self.n_grains, self.ip, self._L, self._Q,
                               self._nq, self._box(), self._law(), self._wh, out, fsum)
            if c <= cap:
                return out[:c], fsum
            cap = c

    def springs(self) -> np.ndarray:
        """Every tangential spring now stretched, m (empty for the viscous law).

        A contact's spring is zero once it has opened, so this holds the
        contacts that have stuck since they formed: grain pairs, projectile
        and walls, in no particular order.
        """
        if self.model.kt_N_per_m == 0:
            return np.empty(0)
        h = np.concatenate([self._L[10][: self._L[2][self.n_grains]],
                            self._Q[5][: self._nq], self._wh.ravel()])
        return h[h != 0]

    def energy(self) -> dict:
        """Kinetic (translation, rotation), elastic and potential energy, J.

        ``elastic`` is ``k delta^2 / 2`` over the contacts, plus
        ``kt xi^2 / 2`` over the tangential springs when there are any.
        """
        contacts, _ = self.contacts()
        xi = self.springs()
        return {
            "kinetic": float(0.5 * np.sum(self.m * (self.vx**2 + self.vy**2))),
            "rotational": float(0.25 * np.sum(self.m * self.r**2 * self.omega**2)),
            "elastic": float(0.5 * self.model.k_N_per_m * np.sum(contacts[:, 6] ** 2)
                             + 0.5 * self.model.kt_N_per_m * np.sum(xi**2)),
            "potential": float(self.g_m_s2 * np.sum(self.m * self.y)),
        }

    def momentum(self) -> np.ndarray:
        """Total linear momentum (px, py), kg m/s."""
        return np.array([np.sum(self.m * self.vx), np.sum(self.m * self.vy)])

    def neighbor_list(self):
        """The grain-grain list as sorted pairs (i < j), shape (p, 2), for checks."""
        pstart, pj = self._L[2], self._L[3]
        i = np.repeat(np.arange(self.n_grains), np.diff(pstart))
        pairs = np.column_stack([i, pj[: pstart[-1]]]).astype(np.int64)
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]

    def projectile_list(self) -> np.ndarray:
        """The grains in the projectile's neighbour list, sorted, for checks (empty without one)."""
        if self.ip < 0:
            return np.empty(0, np.int64)
        return np.sort(self._Q[0][: self._nq])


@contextlib.contextmanager
def _threads_for(n_bodies: int):
    """Run small systems on one thread; restore the thread count after."""
    import numba

    before = numba.get_num_threads()
    if n_bodies < PARALLEL_MIN_BODIES and before > 1:
        numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def check_dt(dt_s, model: ContactModel, m_min_kg: float) -> float:
    """Validate a time step against the stability limit of the lightest contact.

    Raises
    ------
    InputError
        If ``dt_s`` is not positive or exceeds :meth:`ContactModel.stable_dt_s`.

    Warns
    -----
    UserWarning
        If a contact of the lightest bodies lasts fewer than 20 steps.
    """
    dt = V.positive("dt", dt_s, f"The paper uses {C.DT_S:g} s.")
    limit = model.stable_dt_s(m_min_kg)
    if dt >= limit:
        raise InputError(
            f"`dt` = {dt:g} s is unstable for k = {model.k_N_per_m:g} kg/s^2 and the lightest "
            f"mass {m_min_kg:.3g} kg: the stable limit is {limit:.3g} s; use {C.DT_S:g} s as "
            "the paper."
        )
    tc = model.contact_time_s(0.5 * m_min_kg)
    if dt > tc / 20:
        warnings.warn(
            f"dt = {dt:g} s resolves a contact of the lightest grains ({tc:.3g} s) by fewer "
            "than 20 steps; results will depend on dt.", stacklevel=3)
    return dt
