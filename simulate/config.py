"""Configuration of the model, the bed, the projectile and a drop run.

Every configuration is a frozen dataclass validated at construction, so a bad
value is reported where it is given, with the fix, and never reaches a kernel.
A preset is a named set of configurations (:data:`PRESETS`), not a code path.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from granimpact import constants as C
from granimpact import validation as V
from granimpact.errors import InputError

DAMPING_MODES = ("heaviside", "symmetric")
TANGENTIAL_MODES = ("viscous", "spring")


def _check(config, name: str, validator, *args, **kwargs) -> None:
    """Validate the field ``name`` of a frozen dataclass and store the converted value."""
    object.__setattr__(config, name, validator(name, getattr(config, name), *args, **kwargs))


@dataclass(frozen=True)
class ContactModel:
    """The paper's soft-core contact law between any two bodies.

    Parameters
    ----------
    k_N_per_m : float
        Normal spring constant k, kg/s^2 (paper: 3.2e3).
    gamma_n_per_s : float
        Normal viscoelastic constant gamma_n, 1/s (paper: 1e4).
    gamma_s_per_s : float
        Tangential viscous constant gamma_s, 1/s (paper: 8e3).
    mu : float
        Friction coefficient capping the tangential force (paper: 0.28).
    damping : {"heaviside", "symmetric"}
        ``"heaviside"`` (the paper) damps the normal motion only while the
        bodies approach; ``"symmetric"`` damps in both phases, as codes
        without the Heaviside factor do (LAMMPS ``gran/hooke``), for
        cross-checks.
    tangential : {"viscous", "spring"}
        ``"viscous"`` (the paper's Eq. 1) opposes the slip with
        ``min(m_r gamma_s |v_s|, mu |F_n|)``: no static friction.
        ``"spring"`` is the Cundall-Strack form the paper mentions as "more
        realistic": a tangential spring ``kt`` on the slip accumulated
        since the contact began, plus the same damping, capped by
        ``mu |F_n|``; contacts stick until the cap is reached.
    kt_ratio : float
        Tangential stiffness over normal, ``kt / k``, for ``"spring"``
        (default 2/7, the common choice for disks and spheres).

    Notes
    -----
    Pica Ciamarra et al., PRL 92, 194301 (2004), Eq. (1)::

        F_n = -[ k delta + m_r gamma_n |v_n| theta(v_n) ] n_hat
        F_s =  min[ m_r gamma_s |v_s| , mu |F_n| ] s_hat

    See :mod:`simulate.contact` for the law itself.
    """

    k_N_per_m: float = C.K_N_PER_M
    gamma_n_per_s: float = C.GAMMA_N_PER_S
    gamma_s_per_s: float = C.GAMMA_S_PER_S
    mu: float = C.MU
    damping: str = "heaviside"
    tangential: str = "viscous"
    kt_ratio: float = 2.0 / 7.0

    def __post_init__(self):
        _check(self, "k_N_per_m", V.positive, f"The paper uses k = {C.K_N_PER_M:g} kg/s^2.")
        _check(self, "gamma_n_per_s", V.positive, "Use 0 for no normal damping.",
               allow_zero=True)
        _check(self, "gamma_s_per_s", V.positive, "Use 0 for no tangential force.",
               allow_zero=True)
        _check(self, "mu", V.positive, "Use 0 for frictionless contacts.", allow_zero=True)
        _check(self, "damping", V.one_of, DAMPING_MODES)
        _check(self, "tangential", V.one_of, TANGENTIAL_MODES)
        _check(self, "kt_ratio", V.positive, "The usual tangential stiffness is 2/7 of k.")

    @property
    def symmetric(self) -> bool:
        return self.damping == "symmetric"

    @property
    def kt_N_per_m(self) -> float:
        """Tangential stiffness, kg/s^2; 0 for the paper's viscous law."""
        return self.kt_ratio * self.k_N_per_m if self.tangential == "spring" else 0.0

    def stable_dt_s(self, m_min_kg: float) -> float:
        """Largest stable time step for the lightest body of mass ``m_min_kg``, s.

        The stiffest contact is between two of the lightest bodies (reduced
        mass m/2); the explicit scheme is stable for ``omega dt < 2`` and
        ``rate dt < 2`` for every mode of the contact: the normal spring
        ``omega0 = sqrt(k / m_r)``, the normal damping ``gamma_n``, and, in
        the tangential direction, where spin makes the slip three times as
        easy to change (``1/m_A + 1/m_B + r_A^2/I_A + r_B^2/I_B = 3/m_r`` for
        disks), the damping ``3 gamma_s`` and the spring
        ``sqrt(3 kt / m_r)``.
        """
        m_r = 0.5 * m_min_kg
        limits = [2.0 / math.sqrt(self.k_N_per_m / m_r)]
        if self.gamma_n_per_s > 0:
            limits.append(2.0 / self.gamma_n_per_s)
        if self.gamma_s_per_s > 0:
            limits.append(2.0 / (3.0 * self.gamma_s_per_s))
        if self.kt_N_per_m > 0:
            limits.append(2.0 / math.sqrt(3.0 * self.kt_N_per_m / m_r))
        return min(limits)

    def contact_time_s(self, m_r_kg: float) -> float:
        """Duration of an undamped contact of reduced mass ``m_r_kg``: pi sqrt(m_r / k), s."""
        return math.pi * math.sqrt(m_r_kg / self.k_N_per_m)


@dataclass(frozen=True)
class BedConfig:
    """The granular bed: a bidisperse mixture of disks in a box open at the top.

    Parameters
    ----------
    n_small, n_large : int
        Number of small and large disks (paper: 12600 and 2400).
    d_small_m, d_large_m : float
        Diameters, m (paper: d1 = 0.456 cm, d2 = 0.635 cm).
    m_small_kg, m_large_kg : float
        Masses, kg (paper: 0.049 g and 0.097 g).
    width_m : float
        Inner width of the container, m (paper: 225 d1).
    target_area_fraction : float
        The area fraction the preparation is checked against (paper: 0.81).
    tolerance : float
        Allowed deviation of the prepared bed's bulk area fraction.
    g_m_s2 : float
        Gravity, m/s^2.
    """

    n_small: int = C.N_SMALL
    n_large: int = C.N_LARGE
    d_small_m: float = C.D_SMALL_M
    d_large_m: float = C.D_LARGE_M
    m_small_kg: float = C.M_SMALL_KG
    m_large_kg: float = C.M_LARGE_KG
    width_m: float = C.CONTAINER_WIDTH_D1 * C.D_SMALL_M
    target_area_fraction: float = C.AREA_FRACTION
    tolerance: float = 0.02
    g_m_s2: float = C.G_M_S2

    def __post_init__(self):
        for name in ("n_small", "n_large"):
            _check(self, name, V.whole, "Give a count of grains.", minimum=0)
        if self.n_small + self.n_large < 1:
            raise InputError("the bed needs at least one grain: `n_small` + `n_large` is 0.")
        for name in ("d_small_m", "d_large_m", "m_small_kg", "m_large_kg", "width_m"):
            _check(self, name, V.positive, "Give it in SI units (m, kg).")
        _check(self, "g_m_s2", V.positive, "Use 0 to switch gravity off.", allow_zero=True)
        _check(self, "target_area_fraction", V.in_range, 0.0, 0.92,
               f"The paper's bed is at {C.AREA_FRACTION:g}.", closed=False)
        _check(self, "tolerance", V.positive, "Use 0 to accept only the target itself.",
               allow_zero=True)
        if self.width_m < 4 * self.d_large_m:
            raise InputError(
                f"`width_m` = {self.width_m:g} m holds fewer than 4 large grains across; "
                "make the container wider."
            )

    @property
    def n_grains(self) -> int:
        return self.n_small + self.n_large


@dataclass(frozen=True)
class ProjectileConfig:
    """The projectile disk (paper: D = 9.8 d1 = 4.46 cm, 32.2 g)."""

    diameter_m: float = C.PROJECTILE_DIAMETER_M
    mass_kg: float = C.PROJECTILE_MASS_KG

    def __post_init__(self):
        _check(self, "diameter_m", V.positive,
               f"The paper's projectile is {C.PROJECTILE_DIAMETER_M:g} m across.")
        _check(self, "mass_kg", V.positive,
               f"The paper's projectile weighs {C.PROJECTILE_MASS_KG:g} kg.")

    @property
    def radius_m(self) -> float:
        return 0.5 * self.diameter_m


@dataclass(frozen=True)
class SettleConfig:
    """How a bed is prepared: loose placement, then settling under gravity to rest.

    Parameters
    ----------
    dt_s : float
        Time step of the settling run, s. Settling only has to reach a state
        at rest; a step of a few microseconds still resolves every contact by
        more than 50 steps.
    v_rest_m_s : float
        The bed is at rest when the root-mean-square grain speed is below
        this, m/s ...
    hold_s : float
        ... and has stayed so over this long, s.
    max_s : float
        Give up (with an error) after this much simulated time, s.
    lattice_gap : float
        Loose placement: grains sit on a triangular lattice of pitch
        ``(1 + lattice_gap) * d_large`` with random jitter.
    drag_per_s : float
        The fluidizing air: a drag ``-m drag v`` on every grain while the
        placed bed collapses (terminal speed ``g / drag``, 0.2 m/s at the
        default 50 1/s), switched off once the RMS grain speed first falls
        below ``v_rest_m_s``; the rest criterion is then met without it.
        0: none.
    tangential : {"spring", "viscous"}
        Tangential law while settling (the rest of the model is the run's).
        ``"spring"`` (default): the Cundall-Strack form, with static
        friction at the paper's mu, as the experiment's bed is held by the
        static friction of real cylinders. ``"viscous"``: the paper's Eq. 1
        throughout, which packs to about 0.84 (see Notes).

    Notes
    -----
    The paper's force law has no tangential spring, so no static friction:
    a contact under tangential load slips at ``F_t / (m_r gamma_s)``, and a
    packing settled with that law under gravity creeps towards the densest
    frictionless packing (about 0.84 for this mixture), short of the
    experiment's 0.81. Settling with the spring form holds the loose packing,
    and the drag makes the collapse gentle, as the slowly reduced air flow
    does; docs/simulation.md has the area fractions each choice gives.
    "At rest" means an RMS grain speed under 5 mm/s, held for 20 ms: three
    orders of magnitude below the impact speeds (1-4 m/s), kinetic energy
    below 1e-5 of the projectile's at 2.38 m/s (with the viscous law creep
    never stops entirely, so a stricter criterion would never be met).
    """

    dt_s: float = 5e-6
    v_rest_m_s: float = 5e-3
    hold_s: float = 0.02
    max_s: float = 5.0
    lattice_gap: float = 0.05
    drag_per_s: float = 50.0
    tangential: str = "spring"

    def __post_init__(self):
        for name in ("dt_s", "v_rest_m_s", "hold_s", "max_s", "lattice_gap"):
            _check(self, name, V.positive, "See simulate.SettleConfig.")
        _check(self, "drag_per_s", V.positive, "Use 0 for no air drag while settling.",
               allow_zero=True)
        _check(self, "tangential", V.one_of, TANGENTIAL_MODES)


@dataclass(frozen=True)
class Preset:
    """A named configuration of model, bed and projectile."""

    name: str
    model: ContactModel = field(default_factory=ContactModel)
    bed: BedConfig = field(default_factory=BedConfig)
    projectile: ProjectileConfig = field(default_factory=ProjectileConfig)
    settle: SettleConfig = field(default_factory=SettleConfig)
    description: str = ""

    def to_dict(self) -> dict:
        """The preset as plain data (what a sweep's task carries and its key hashes)."""
        return asdict(self)

    def __post_init__(self):
        for name, kind in (("model", ContactModel), ("bed", BedConfig),
                           ("projectile", ProjectileConfig), ("settle", SettleConfig)):
            value = getattr(self, name)
            if not isinstance(value, kind):
                raise InputError(f"`{name}` of a preset must be a simulate.{kind.__name__}, "
                                 f"got {type(value).__name__}.")


PRESETS: dict[str, Preset] = {
    "paper": Preset(
        name="paper",
        description="The paper's bed: 12600 + 2400 disks, 225 d1 wide, projectile 9.8 d1, 657 m1.",
    ),
    "small": Preset(
        name="small",
        bed=BedConfig(n_small=1680, n_large=320, width_m=80 * C.D_SMALL_M),
        description=(
            "A 2000-grain bed with the paper's grains, 80 d1 wide, for quick runs and tests; "
            "deep enough for impacts up to about 1 m/s."
        ),
    ),
    "tiny": Preset(
        name="tiny",
        bed=BedConfig(n_small=252, n_large=48, width_m=30 * C.D_SMALL_M),
        projectile=ProjectileConfig(diameter_m=2 * C.D_SMALL_M * 2, mass_kg=16 * C.M_SMALL_KG),
        description="300 grains and a 4 d1 projectile: the test suite's bed.",
    ),
}


def get_preset(name: str) -> Preset:
    """The preset called ``name``; :class:`InputError` naming the known ones otherwise."""
    try:
        return PRESETS[name]
    except KeyError:
        raise InputError(
            f"unknown preset {name!r}; choose one of {', '.join(sorted(PRESETS))}."
        ) from None
