"""The paper's numbers and the defaults every part shares, each defined once.

Pica Ciamarra, Lara, Lee, Goldman, Vishik and Swinney, *Dynamics of drag and
force distributions for projectile impact in a granular medium*, PRL 92,
194301 (2004). Each constant names where in the paper it comes from. Every
module, every command-line default and every docstring example takes its
value from here; nothing else retypes it.
"""

from __future__ import annotations

# --------------------------------------------------------------------------
# physics
# --------------------------------------------------------------------------

G_M_S2 = 9.81
"""Gravity, m/s^2: the g of the paper's a_y = alpha v0 g (Results, Fig. 2 inset)."""

# --------------------------------------------------------------------------
# the experiment and the model (the paper's Methods)
# --------------------------------------------------------------------------

D_SMALL_M = 0.456e-2
"""Small grain diameter d1, m (Methods: 0.456 cm)."""

D_LARGE_M = 0.635e-2
"""Large grain diameter d2, m (Methods: 0.635 cm)."""

M_SMALL_KG = 0.049e-3
"""Small grain mass m1, kg (Methods: 0.049 g)."""

M_LARGE_KG = 0.097e-3
"""Large grain mass m2, kg (Methods: 0.097 g)."""

N_SMALL, N_LARGE = 12600, 2400
"""Grains of each size (Methods: 12600 and 2400; the simulation's 15,000 disks)."""

CONTAINER_WIDTH_D1 = 225
"""Container width in small-grain diameters (Methods: 225 d1)."""

AREA_FRACTION = 0.81
"""Area fraction of the bed (Methods: 81 +- 2 %)."""

PROJECTILE_DIAMETER_M = 4.46e-2
"""Projectile diameter D, m (Methods: 4.46 cm; Fig. 1 caption: 9.8 d1)."""

PROJECTILE_MASS_KG = 32.2e-3
"""Projectile mass, kg (Methods: 32.2 g; Fig. 1 caption: 657 m1)."""

K_N_PER_M = 3.2e3
"""Normal spring constant k, kg/s^2 (Methods, Eq. 1: 3.2e3)."""

GAMMA_N_PER_S = 1e4
"""Normal viscoelastic constant gamma_n, 1/s (Methods, Eq. 1: 1e4)."""

GAMMA_S_PER_S = 8e3
"""Tangential viscous constant gamma_s, 1/s (Methods, Eq. 1: 8e3)."""

MU = 0.28
"""Friction coefficient mu (Methods, Eq. 1: 0.28)."""

DT_S = 1e-6
"""The simulation's time step, s (Methods: 1 us)."""

# --------------------------------------------------------------------------
# what the paper reports (the reference table of shared/design.md)
# --------------------------------------------------------------------------

ALPHA_S_PER_CM = (0.0064, 0.0001)
"""alpha and its error, s/cm: a_y = alpha v0 g in the penetration regime (Results, Fig. 2)."""

STOPPING_TIME_S = 0.15
"""Stopping time 1/(alpha g), s, independent of v0 (Results)."""

IMPACT_END_S = 0.02
"""End of the impact regime, s (Fig. 3 caption: penetration is 0.02-0.15 s)."""

COLLAPSE_S = 0.15
"""Start of the collapse regime, s (Fig. 3 caption; about 1/(alpha g))."""

BETA = (2.1, 0.2)
"""Exponent and error of the acceleration spectrum f^-beta, 0.02-0.15 s (Fig. 3 caption)."""

BETA_V0_M_S = 2.38
"""Impact speed of the spectrum and mean-force figures, m/s (Figs. 3 and 4 captions)."""

MEAN_FORCE_N = 0.57
"""Mean force on the projectile over :data:`FORCE_WINDOW_S` at 2.38 m/s, N (Fig. 4 caption)."""

FORCE_WINDOW_S = (0.100, 0.108)
"""Window of the per-grain contact forces on the projectile, s (Fig. 4 caption)."""

SNAPSHOT_TIMES_S = (0.02, 0.05, 0.12, 0.20)
"""Times of P(F, t), s, at v0 = 1.12 m/s (Fig. 5 caption)."""

FIG1_TIMES_S = (0.016, 0.08, 0.15)
"""Times of the snapshots of Fig. 1, s: one in each regime (Fig. 1's panels)."""

RUN_SNAPSHOT_TIMES_S = tuple(sorted(set(SNAPSHOT_TIMES_S) | set(FIG1_TIMES_S)))
"""The bed snapshots a simulation takes by default, s: those of Figs. 1 and 5."""

FIG5_V0_M_S = 1.12
"""Impact speed of the force distributions, m/s (Fig. 5 caption: 112 cm/s)."""

SEMICIRCLE_RADIUS_D = 1.5
"""Radius of the semicircle at the projectile's lowest point where P(F) is taken, in D
(Results, after Fig. 5)."""

FSTAR_SLOPE_MN_S_PER_CM = (0.047, 0.004)
"""Slope of F* against v0 and its error, mN s/cm (Fig. 5 caption; 50-run averages)."""

PAPER_VELOCITIES_M_S = (1.12, 1.73, 2.38, 3.00, 3.63)
"""Impact speeds of a sweep over the paper's range, m/s: its quoted 1.12, 2.38 and
3.63 m/s (Figs. 2-5) and two between."""

# --------------------------------------------------------------------------
# shared defaults (one value for every verb and function that takes them)
# --------------------------------------------------------------------------

DURATION_S = 0.3
"""Simulated time after impact, s: the paper's runs reach the collapse (0.15 s) and beyond."""

RECORD_INTERVAL_S = 1e-5
"""Trajectory sampling interval of a simulation, s (100 kHz)."""

SKIN_M = 5e-4
"""Neighbour-list skin, m."""
