"""The contact law of the paper, for one contact (the scalar layer).

Pica Ciamarra et al., PRL 92, 194301 (2004), Eq. (1): any two bodies A and B
in contact (grain, projectile or wall) exert on each other::

    F_n = -[ k delta + m_r gamma_n |v_n| theta(v_n) ] n_hat
    F_s =  min[ m_r gamma_s |v_s| , mu |F_n| ] s_hat

``delta`` is the overlap, ``m_r = m_A m_B / (m_A + m_B)`` the reduced mass (a
wall is infinitely heavy, so ``m_r`` is the body's mass), ``v_n`` and ``v_s``
the normal and tangential components of the relative velocity of the two
surfaces at the contact, spin included. ``theta`` (Heaviside) makes the
damping act only while the bodies approach (``v_n > 0`` here), so the normal
force is never attractive. ``s_hat`` opposes the tangential slip.

These functions are plain Python on scalars, marked ``register_jitable`` so
that the numba kernels (:mod:`simulate._kernels`) compile the very same
functions: the law exists once. The
pair kernel (:func:`pair_force`) builds on them, and the neighbour-list driver
(:class:`simulate.Simulation`) applies the kernel over all contacts.

The paper also ran "a more realistic form for F_s" (its ref. [Cu79],
Cundall and Strack 1979), a tangential spring that gives true static
friction; :func:`tangential_spring_force` is that form
(``ContactModel(tangential="spring")``), used by default only to prepare
beds (see :class:`simulate.SettleConfig`).
"""

from __future__ import annotations

import math

from numba.extending import register_jitable

from granimpact import constants as C
from granimpact import validation as V


@register_jitable
def normal_force(delta, vn, m_r, k, gamma_n, symmetric):
    """Magnitude of the repulsive normal force of one contact, N.

    Parameters
    ----------
    delta : float
        Overlap, m (> 0 in contact).
    vn : float
        Normal approach speed, m/s: positive while the bodies approach.
    m_r : float
        Reduced mass, kg.
    k, gamma_n : float
        Spring constant (kg/s^2) and normal damping constant (1/s).
    symmetric : bool
        Damp in both phases (no Heaviside factor).

    Returns
    -------
    float
        ``k delta + m_r gamma_n vn`` while approaching (or always when
        ``symmetric``), ``k delta`` while separating. With ``symmetric`` it
        may be negative (attractive) late in a fast separation, as in codes
        without the Heaviside factor.
    """
    # branch-free where it matters: the sign of vn is unpredictable in a bed
    v = vn if symmetric else max(vn, 0.0)
    return k * delta + m_r * gamma_n * v


@register_jitable
def tangential_force(vt, fn, m_r, gamma_s, mu):
    """Signed tangential force of one contact along the slip axis, N.

    Parameters
    ----------
    vt : float
        Tangential slip speed of A's surface relative to B's, m/s (signed).
    fn : float
        Normal force of the contact (:func:`normal_force`), N.
    m_r, gamma_s, mu : float
        Reduced mass (kg), tangential damping (1/s), friction coefficient.

    Returns
    -------
    float
        ``-sign(vt) min(m_r gamma_s |vt|, mu |fn|)``: the force on A opposes
        its slip, and is capped by Coulomb's ``mu |F_n|``.
    """
    f = min(m_r * gamma_s * abs(vt), mu * abs(fn))
    return -math.copysign(f, vt)  # branch-free; f = 0 when vt = 0


@register_jitable
def tangential_spring_force(xi, vt, fn, m_r, kt, gamma_s, mu):
    """Cundall-Strack tangential force of one contact, and its updated spring, N and m.

    Parameters
    ----------
    xi : float
        Tangential spring: the slip of A's surface relative to B's
        accumulated since the contact began (signed, along ``t_hat``), this
        step's slip included, m.
    vt : float
        Tangential slip speed, m/s (signed).
    fn : float
        Normal force of the contact, N.
    m_r, kt, gamma_s, mu : float
        Reduced mass (kg), tangential stiffness (kg/s^2), tangential
        damping (1/s), friction coefficient.

    Returns
    -------
    ft : float
        ``-(kt xi + m_r gamma_s vt)``, capped in magnitude by ``mu |fn|``.
    xi : float
        The spring after the step: unchanged while the contact sticks; while
        it slides, shortened so that the spring and the damping together give
        the Coulomb force exactly (the form LAMMPS' ``linear_history`` uses).

    Notes
    -----
    In two dimensions the tangent of a contact is the left normal of its
    normal, so the spring is one signed number and needs no rotation as
    the contact rolls round.
    """
    damp = m_r * gamma_s * vt
    ft = -(kt * xi + damp)
    cap = mu * abs(fn)
    if abs(ft) > cap:
        ft = math.copysign(cap, ft)
        xi = -(ft + damp) / kt
    return ft, xi


@register_jitable
def pair_force(dx, dy, dvx, dvy, wa, ra, wb, rb, m_r, k, gamma_n, gamma_s, mu, symmetric,
               xi=0.0, kt=0.0, dt=0.0):
    """Force of body B on body A for one pair of disks (or a disk and a wall).

    Parameters
    ----------
    dx, dy : float
        Centre of B minus centre of A, m. For a wall, the vector from A's
        centre to its nearest point on the wall.
    dvx, dvy : float
        Velocity of A minus velocity of B, m/s.
    wa, ra, wb, rb : float
        Spins (rad/s, counter-clockwise positive) and radii (m) of A and B;
        a wall has ``wb = rb = 0``.
    m_r : float
        Reduced mass, kg (a wall: A's mass).
    k, gamma_n, gamma_s, mu, symmetric
        The contact model (:class:`simulate.ContactModel`).
    xi, kt, dt : float, optional
        Only for the tangential spring (``kt > 0``): the spring before this
        step (m), the tangential stiffness (kg/s^2) and the time over which
        the slip ``vt dt`` is added to it (s; 0 to evaluate without
        advancing). With ``kt = 0`` (default) the tangential force is the
        paper's viscous one.

    Returns
    -------
    fx, fy : float
        Force on A, N (B feels the opposite).
    fn : float
        Normal force, N, repulsive positive (0 if not in contact).
    ft : float
        Tangential force on A along ``t_hat = (-n_y, n_x)``, N.
    la, lb : float
        Lever arms, m: the torque on A is ``la ft``, on B ``lb ft``.
    xi : float
        The tangential spring after the step, m (0 without a spring, and
        when the bodies are apart: a contact that opens forgets it).

    Notes
    -----
    ``n_hat`` is the unit vector from A to B and ``t_hat`` its left normal.
    The contact point is the middle of the overlap, at ``la = r_A - delta/2``
    from A's centre and ``lb = r_B - delta/2`` from B's (``la + lb`` is the
    centre distance, so friction conserves angular momentum exactly). The
    relative surface velocity there is ``(v_A - v_B) + (omega_A la + omega_B
    lb) t_hat``; ``v_n`` is its component along ``n_hat`` (positive while
    approaching) and ``v_t`` along ``t_hat``.
    """
    d2 = dx * dx + dy * dy
    rs = ra + rb
    if d2 >= rs * rs or d2 == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    inv_d = 1.0 / d
    nx = dx * inv_d
    ny = dy * inv_d
    delta = rs - d
    la = ra - 0.5 * delta
    lb = rb - 0.5 * delta
    vn = dvx * nx + dvy * ny
    vt = (dvy * nx - dvx * ny) + (wa * la + wb * lb)  # grouped: exact under A <-> B
    fn = normal_force(delta, vn, m_r, k, gamma_n, symmetric)
    if kt > 0.0:
        ft, xi = tangential_spring_force(xi + vt * dt, vt, fn, m_r, kt, gamma_s, mu)
    else:
        ft = tangential_force(vt, fn, m_r, gamma_s, mu)
        xi = 0.0
    fx = -fn * nx - ft * ny
    fy = -fn * ny + ft * nx
    return fx, fy, fn, ft, la, lb, xi

def binary_collision(v, m_r, k, gamma_n, symmetric=False):
    """Restitution coefficient and contact time of a head-on collision.

    The overlap obeys the piecewise-linear equation of the normal law::

        m_r delta'' = -k delta - m_r gamma_n delta'   while delta' > 0 (approach)
        m_r delta'' = -k delta                        while delta' < 0 (separation)

    (damped in both phases when ``symmetric``), from ``delta = 0``,
    ``delta' = v``, until ``delta`` returns to 0.

    Parameters
    ----------
    v : float
        Normal approach speed at first contact, m/s (> 0).
    m_r : float
        Reduced mass, kg.
    k, gamma_n : float
        Spring (kg/s^2) and damping (1/s) constants.
    symmetric : bool
        No Heaviside factor.

    Returns
    -------
    e : float
        Restitution coefficient, separation speed over approach speed.
    t_c : float
        Contact duration, s.

    Notes
    -----
    With ``omega0^2 = k / m_r`` and ``omega_d^2 = omega0^2 - gamma^2/4``
    (underdamped), the approach lasts ``t1 = atan2(2 omega_d, gamma) / omega_d``
    and reaches ``delta_max = (v / omega_d) exp(-gamma t1 / 2) sin(omega_d t1)``;
    the undamped separation then lasts a quarter period ``pi / (2 omega0)`` and
    leaves at ``omega0 delta_max``. Symmetric damping gives the textbook
    ``e = exp(-gamma pi / (2 omega_d))``, ``t_c = pi / omega_d``.
    Independent of ``v``: the law is linear.

    Examples
    --------
    The paper's small grain on a large one, with its law and damped in both
    phases:

    >>> m_r = C.M_SMALL_KG * C.M_LARGE_KG / (C.M_SMALL_KG + C.M_LARGE_KG)
    >>> e, t_c = binary_collision(1.0, m_r, C.K_N_PER_M, C.GAMMA_N_PER_S)
    >>> round(e, 3), round(t_c * 1e6)  # restitution, contact time in us
    (0.544, 280)
    >>> e, t_c = binary_collision(1.0, m_r, C.K_N_PER_M, C.GAMMA_N_PER_S, symmetric=True)
    >>> round(e, 3), round(t_c * 1e6)
    (0.16, 367)
    """
    v = V.positive("v", v, "Give the normal approach speed in m/s.")
    m_r = V.positive("m_r", m_r, "Give the reduced mass in kg.")
    k = V.positive("k", k, f"The paper uses k = {C.K_N_PER_M:g} kg/s^2.")
    gamma_n = V.positive("gamma_n", gamma_n, "Use 0 for no damping.", allow_zero=True)
    w0 = math.sqrt(k / m_r)
    g = gamma_n
    if symmetric:
        wd = math.sqrt(w0 * w0 - 0.25 * g * g)
        return math.exp(-g * math.pi / (2 * wd)), math.pi / wd
    disc = w0 * w0 - 0.25 * g * g
    if disc > 0:
        wd = math.sqrt(disc)
        t1 = math.atan2(2 * wd, g) / wd
        dmax = v / wd * math.exp(-0.5 * g * t1) * math.sin(wd * t1)
    elif disc == 0:
        t1 = 1.0 / w0
        dmax = v * t1 * math.exp(-w0 * t1)
    else:
        q = math.sqrt(-disc)
        s1, s2 = -0.5 * g + q, -0.5 * g - q
        t1 = math.log(s2 / s1) / (s1 - s2)
        dmax = v / (s1 - s2) * (math.exp(s1 * t1) - math.exp(s2 * t1))
    return w0 * dmax / v, t1 + 0.5 * math.pi / w0
