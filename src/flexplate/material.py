"""Material and plate section, validated on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import InputError


def _check_number(name: str, value, allowed: str, ok) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} is not a number; allowed: {allowed}") from None
    if not math.isfinite(v) or not ok(v):
        raise InputError(f"{name} = {value!r} is not allowed; allowed: {allowed}")
    return v


def _in_range(v: float) -> bool:
    # physical values lie far inside; beyond, products such as E h^3 over- or underflow
    return 1e-30 <= v <= 1e30


@dataclass(frozen=True)
class Material:
    """Linear elastic isotropic material.

    Parameters
    ----------
    E : float
        Young's modulus [Pa], > 0.
    nu : float
        Poisson's ratio [-], -1 < nu < 0.5.
    rho : float
        Mass density [kg/m^3], > 0.
    """

    E: float = 1.0
    nu: float = 0.3
    rho: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "E", _check_number("E", self.E, "1e-30 <= E <= 1e30 [Pa]", _in_range))
        object.__setattr__(
            self, "nu", _check_number("nu", self.nu, "-1 < nu < 0.5", lambda v: -1 < v < 0.5)
        )
        object.__setattr__(self, "rho", _check_number("rho", self.rho, "1e-30 <= rho <= 1e30 [kg/m^3]", _in_range))

    @property
    def G(self) -> float:
        """Shear modulus [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def lame_lambda(self) -> float:
        """Lame's first parameter of the 3-D law [Pa] (G is the second)."""
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))

    def membrane_frequency(self, length: float) -> float:
        """The membrane frequency scale ``sqrt(E / (rho L^2 (1 - nu^2)))`` of a plate of extent
        ``length`` L [m] [rad/s]: the inverse of the time a plane-stress wave takes over L."""
        return math.sqrt(self.E / (self.rho * length**2 * (1.0 - self.nu**2)))


@dataclass(frozen=True)
class Section:
    """A plate of uniform thickness made of one material.

    Parameters
    ----------
    material : Material
    thickness : float
        Plate thickness h [m], > 0.
    """

    material: Material
    thickness: float

    def __post_init__(self):
        if not isinstance(self.material, Material):
            raise InputError(f"material = {self.material!r} is not a flexplate.Material")
        object.__setattr__(
            self,
            "thickness",
            _check_number("thickness", self.thickness, "1e-30 <= thickness <= 1e30 [m]", _in_range),
        )

    @property
    def D(self) -> float:
        """Bending stiffness E h^3 / (12 (1 - nu^2)) [N m]."""
        m = self.material
        return m.E * self.thickness**3 / (12.0 * (1.0 - m.nu**2))

    def bending_frequency(self, length: float) -> float:
        """The bending frequency scale ``pi^2 sqrt(D / (rho h L^4))`` of a plate of extent
        ``length`` L [m] [rad/s]: a simply supported square of side L vibrates first at twice it."""
        return math.pi**2 * math.sqrt(self.D / (self.material.rho * self.thickness * length**4))

    def frequency_scale(self, length: float, kind: str = "transverse") -> float:
        """The scale of modes of ``kind`` [rad/s]: :meth:`Material.membrane_frequency` for
        ``"inplane"``, :meth:`bending_frequency` for the others."""
        return self.material.membrane_frequency(length) if kind == "inplane" else self.bending_frequency(length)

    def plane_stress(self):
        """Plane-stress matrix D2 of Eq. (41) [Pa], acting on (e_xx, e_yy, 2 e_xy)."""
        import numpy as np

        m = self.material
        return (m.E / (1.0 - m.nu**2)) * np.array(
            [[1.0, m.nu, 0.0], [m.nu, 1.0, 0.0], [0.0, 0.0, 0.5 * (1.0 - m.nu)]]
        )
