"""The flying plate: a free plate thrown tumbling while it vibrates at large amplitude, no
loads, integrated by the energy-momentum scheme and by undamped generalized-alpha.

The set-up (an equivalent of the "flying" plates and shells of the energy-momentum
literature, Simo and Tarnow 1994, Betsch and Saenger 2009, without their initial load pulse:
the motion starts from velocities): a soft square plate, a = 1 m, h = 0.02 m, E = 1e5 Pa,
nu = 0.3, rho = 1 kg/m^3, thrown with the rigid velocity ``v_c + omega x (x - c)``,
``omega = (0.5, 2.0, 3.0) rad/s`` about its centre c, ``v_c = (0.2, -0.1, 0.3) m/s``, plus the
velocity field of its first elastic mode (the free square's twist), its fastest node at 1 m/s:
it deforms to several thicknesses while it turns (examples/flying-plate.toml is the same run by
the energy-momentum scheme). Free of loads, the
energy and both momenta are constant: the energy-momentum scheme keeps them to its Newton
tolerance, generalized-alpha (rho_inf = 1: the trapezoidal rule) keeps the linear momentum and
lets energy and angular momentum drift by its O(dt^2) error.
"""

from __future__ import annotations

import numpy as np

from . import Example, check


def _thrown(element: str, mesh: int):
    """The model and its initial velocity."""
    from ..analysis.modal import ModalSettings, modal
    from ..elements.base import element_class
    from ..material import Material, Section
    from ..mesh import rectangle_quads, rectangle_triangles
    from ..model import Model
    from ..system import rigid_velocity, scaled_to_speed

    cls = element_class(element)
    m = rectangle_triangles(mesh, pattern="diamond") if cls.cell_type == "triangle" else rectangle_quads(mesh)
    model = Model(m, cls, Section(Material(1.0e5, 0.3, 1.0), 0.02), "FFFF", "full")
    c = m.points.mean(axis=0)
    v0 = rigid_velocity(model, model.q0, (0.5, 2.0, 3.0), (0.2, -0.1, 0.3), origin=c)
    # the first elastic mode (the free square's twist), its fastest node at 1 m/s: as the model
    # file's initial_velocity = {..., mode = 1, amplitude = 1.0} (examples/flying-plate.toml)
    phi = modal(model, ModalSettings(n_modes=1)).shapes[:, 0]
    twist, _ = scaled_to_speed(phi, model.kernel.node_translations(phi), 1.0)
    return model, v0 + twist


def _drifts(res) -> tuple[float, float, float]:
    E, P, L = res.energy, np.array(res.momentum), np.array(res.angular_momentum)
    return (float(np.abs(E - E[0]).max() / E[0]), float(np.abs(P - P[0]).max() / np.linalg.norm(P[0])),
            float(np.abs(L - L[0]).max() / np.linalg.norm(L[0])))


def flying_plate(element: str = "ancf-tp", mesh: int = 4, t_end: float = 5.0, dt: float = 0.01,
                 progress=None) -> dict:
    """The flying plate by both schemes, ``t_end / dt`` steps each."""
    from ..analysis.dynamic import DynamicSettings, integrate
    from ..errors import DynamicsError

    model, v0 = _thrown(element, mesh)
    at = (lambda what: None if progress is None else (lambda t: progress(f"{what}: t = {t:.4g} s")))
    em = integrate(model, DynamicSettings(dt=dt, t_end=t_end, scheme="energy-momentum", tol=1e-11),
                   v0=v0, progress=at("energy-momentum"))
    dE, dP, dL = _drifts(em)
    try:
        ga = integrate(model, DynamicSettings(dt=dt, t_end=t_end, rho_inf=1.0, tol=1e-11, energy_step_tol=1.0),
                       v0=v0, progress=at("generalized-alpha"))
        ga_E, _, ga_L = _drifts(ga)
        ga_note = "completed"
    except DynamicsError as exc:
        ga, ga_E, ga_L, ga_note = exc.partial, float("nan"), float("nan"), f"failed: {exc}"
    deformation = max(em.strain) / em.kinetic[0]
    return {
        "name": "flying-plate", "element": model.kernel.name, "mesh": {"nx": mesh, "ny": mesh},
        "checks": [
            check("energy drift (relative; Newton tolerance 1e-11 per step)", dE, 0.0, 1e-9),
            check("linear momentum drift (relative)", dP, 0.0, 1e-9),
            check("angular momentum drift (relative)", dL, 0.0, 1e-9),
            check("largest strain energy / initial kinetic energy (a large deformation)", deformation, 0.01, 0.0,
                  at_least=True),
        ],
        "generalized_alpha": {"rho_inf": 1.0, "outcome": ga_note, "energy_drift": ga_E, "angular_momentum_drift": ga_L},
        "series": {"t": em.t, "energy": em.energy.tolist(), "strain_energy": list(em.strain),
                   "momentum": np.array(em.momentum).tolist(), "angular_momentum": np.array(em.angular_momentum).tolist(),
                   "generalized_alpha_energy": [] if ga is None else ga.energy.tolist(),
                   "generalized_alpha_t": [] if ga is None else list(ga.t)},
    }


EXAMPLES = (
    Example("flying-plate", "free plate thrown tumbling: the energy-momentum scheme's invariants", flying_plate,
            ("ancf-tp",), 4),
)
