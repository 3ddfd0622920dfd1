"""Modes of a plate spinning steadily about an axis, seen in the turning frame.

The centrifugal equilibrium (``loads.Centrifugal``, by Newton with load steps), then the
modes about it with the spin softening, with or without the Coriolis coupling
(``gyroscopic_modal`` / ``modal``). Both the command line (``flexplate modal --spin``)
and model files (``spin`` in a modal block) run through :func:`spinning_modes`.

No silent wrong answers:

- a free plate has a steady state in the turning frame only about an axis through its
  centre of mass: the default axis point of a free plate is its centroid, and a loaded
  free translation is refused (``check_restrained``);
- a spin that stretches the plate by more than ``MAX_STRETCH`` (a linear elastic law
  means nothing there; the audit's ``--spin 1e6`` stretched it a million-fold) is
  refused with the stretch it would give;
- a spectrum with more rigid modes than a plate has rigid motions is no result.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import AnalysisFailure, InputError
from ..model import Model

#: largest relative elongation of a cell edge accepted for the stretched state
MAX_STRETCH = 0.5
#: a plate has at most six rigid motions
MAX_RIGID = 6


@dataclass(frozen=True, eq=False)
class SpinningModes:
    """Modes of a spinning plate in its turning frame.

    Attributes
    ----------
    rate : spin rate Omega [rad/s]
    axis, centre : the spin axis (unit vector) and a point on it, global axes [m]
    q : the centrifugally stretched equilibrium (all coordinates)
    stretch : largest relative elongation of a cell edge in it
    omega : (k,) frequencies [rad/s]; growth : (k,) real parts of the eigenvalues [1/s]
    shapes : (n_dofs, k) mode shapes (complex with the Coriolis coupling)
    kind : list of "transverse" / "inplane"
    rigid_modes : int
    coriolis : bool
    """

    rate: float
    axis: np.ndarray
    centre: np.ndarray
    q: np.ndarray
    stretch: float
    omega: np.ndarray
    growth: np.ndarray
    shapes: np.ndarray
    kind: list = field(default_factory=list)
    rigid_modes: int = 0
    coriolis: bool = True

    @property
    def f(self) -> np.ndarray:
        return self.omega / (2 * np.pi)


def edge_stretch(model: Model, q) -> float:
    """Largest relative elongation ``|l / l0 - 1|`` of the cell edges in configuration ``q``
    (element-independent: node positions only)."""
    el = model.layout
    x, x0 = el.node_translations(q), el.node_translations(model.q0)
    cells = model.mesh.cells
    a, b = cells.ravel(), np.roll(cells, -1, axis=1).ravel()
    l0 = np.linalg.norm(x0[a] - x0[b], axis=1)
    return float(np.max(np.abs(np.linalg.norm(x[a] - x[b], axis=1) / l0 - 1.0)))


def default_centre(model: Model) -> np.ndarray:
    """The point the spin axis passes through: a free plate's centroid (the only steady
    state), otherwise the global origin (a plate held at its supports)."""
    if not model.fixed_mask.any():
        return model.mesh.points.mean(axis=0)
    return np.zeros(3)


def spinning_modes(model: Model, rate: float, axis=None, centre=None, n_modes: int = 10, coriolis: bool = True,
                   n_steps: int = 4, kind: str | None = None, modal_settings: dict | None = None,
                   dense_limit: int = 400, progress=None) -> SpinningModes:
    """The centrifugal equilibrium of ``model`` spinning at ``rate`` [rad/s] about ``axis``
    (default: the plate normal) through ``centre`` (default: :func:`default_centre`), then
    its modes in the turning frame. The element's state (the DKT's frames) is restored.

    Raises
    ------
    InputError
        A spin that stretches the plate by more than ``MAX_STRETCH``.
    AnalysisFailure
        A spectrum with more rigid modes than a plate has rigid motions.
    """
    from ..loads import Centrifugal
    from .modal import ModalSettings, gyroscopic_modal, modal
    from .nonlinear import NewtonSettings, solve_static

    W = float(rate)
    axis = model.mesh.frame[:, 2] if axis is None else np.asarray(axis, float)
    centre = default_centre(model) if centre is None else np.asarray(centre, float)
    cen = Centrifugal(W, tuple(axis), tuple(centre))  # validates rate, axis and centre
    axis = np.asarray(cen.axis, float) / np.linalg.norm(cen.axis)
    kernel = model.kernel
    state = kernel.state()
    try:
        m = model.section.material
        negligible = m.rho * W**2 * max(model.mesh.size) ** 2 / m.E < 1e-16  # the stretch scale, below round-off
        q = model.q0 if negligible else solve_static(model, [cen], NewtonSettings(n_steps=n_steps)).q
        stretch = edge_stretch(model, q)
        if not stretch <= MAX_STRETCH:
            raise InputError(f"spin = {W:.6g} rad/s stretches the plate by {stretch:.3g} (the largest relative "
                             f"elongation of a cell edge); allowed: spins that stretch it by at most "
                             f"{MAX_STRETCH:g}, where a linear elastic law still means something")
        if progress is not None:
            progress("centrifugal equilibrium")
        _, Kc = cen.evaluate(model, q)
        if coriolis:
            gyro = gyroscopic_modal(model, tuple(W * axis), n_modes=n_modes, q=q, extra_stiffness=-Kc,
                                    dense_limit=dense_limit)
            out = SpinningModes(W, axis, centre, q, stretch, gyro.omega, gyro.growth, gyro.shapes, gyro.kind,
                                int(gyro.rigid_modes), True)
        else:
            res = modal(model, ModalSettings(n_modes=n_modes, kind=kind, **(modal_settings or {})), q=q,
                        extra_stiffness=-Kc)
            out = SpinningModes(W, axis, centre, q, stretch, res.omega, np.zeros(len(res.omega)), res.shapes,
                                res.kind, int(res.rigid_modes), False)
        if progress is not None:
            progress("modal solve")
    finally:
        kernel.set_state(state)
    if out.rigid_modes > MAX_RIGID:
        raise AnalysisFailure(f"the spinning plate's spectrum has {out.rigid_modes} zero modes, more than a plate's "
                              f"{MAX_RIGID} rigid motions: no result (spin {W:.6g} rad/s)")
    return out
