"""A small grain resting on the floor, the starting state of the friction tests."""

from simulate import ContactModel, Simulation

R, M, G = 0.228e-2, 0.049e-3, 9.81


def on_floor(model: ContactModel | None = None, *, vx=0.0, omega=0.0) -> Simulation:
    """One small grain on the floor at its equilibrium overlap m g / k, moving as given."""
    model = model or ContactModel()
    y = R - M * G / model.k_N_per_m
    return Simulation([0.5], [y], [R], [M], vx=[vx], omega=[omega], width_m=1.0, model=model,
                      g_m_s2=G, dt_s=1e-6)


def lever(model: ContactModel) -> float:
    """The contact point's distance from the centre: the middle of the overlap."""
    return R - M * G / model.k_N_per_m / 2
