"""The paper's dimensionless frequencies (its Sec. 4): ``Omega = omega / omega_0`` for the
transverse modes, ``omega_0 = pi^2 sqrt(D / (rho h a^4))``, and ``Omega = omega / omega_n`` for
the in-plane ones, ``omega_n = sqrt(E / (rho a^2 (1 - nu^2)))``, with ``a`` the plate's length
along its first axis. The core gives frequencies in rad/s; these scales are the paper's."""

from __future__ import annotations

import numpy as np


def omega0(model) -> float:
    """omega_0 = pi^2 sqrt(D / (rho h a^4)) of the model's plate [rad/s]."""
    return model.section.bending_frequency(model.mesh.size[0])


def omega_n(model) -> float:
    """omega_n = sqrt(E / (rho a^2 (1 - nu^2))) of the model's plate [rad/s]."""
    return model.section.material.membrane_frequency(model.mesh.size[0])


def Omega(model, result) -> np.ndarray:
    """The paper's Omega of each mode of ``result`` (a ``ModalResult``) by its kind: omega over
    omega_n for in-plane modes, over omega_0 for the others."""
    a = model.mesh.size[0]
    return np.array([o / model.section.frequency_scale(a, k) for o, k in zip(result.omega, result.kind, strict=True)])
