"""The energy balance of a time integration: the monitor that rejects energy-creating steps
and stops a run whose balance leaves its bound (``DynamicSettings.energy_tol``,
``energy_step_tol``)."""

from __future__ import annotations

import numpy as np

from ..system import mass_velocity


class EnergyMonitor:
    """The energy balance of a run: ``E = T + V_strain + V_gravity`` against the work ``W`` of
    the loads, the supports (reaction times velocity on the fixed coordinates) and the
    damping, integrated by the trapezoidal rule over each step.

    ``step_work``: the steps give the supports' work over the step itself (the energy-momentum
    scheme's reactions are the step's mean ones, their power belongs to its mid time), in the
    place of the supports' power at the step's end."""

    def __init__(self, sysm, settings, q, v, M, p_support, res, step_work: bool = False):
        self.sysm, self.s = sysm, settings
        self.step_work = step_work
        self.E = self._energies(q, v, M @ v)
        self.E0 = sum(self.E)
        self.Vg0 = self.E[2]
        self.P = sysm.load_power(q, v, 0.0) + (0.0 if step_work else p_support)
        self.W = 0.0
        self.scale = self._scale(self.E, 0.0)
        self._pending = None

    def _energies(self, q, v, Mv):
        """Kinetic, strain and gravity energy of the state; ``Mv = M(q) v``."""
        return (0.5 * float(v @ Mv), self.sysm.strain_energy(q), self.sysm.gravity_potential(q))

    def _scale(self, E, W):
        # the energy that moves around: kinetic and strain, the potential released, the work done
        return max(E[0] + abs(E[1]), abs(E[2] - self.Vg0), abs(W))

    def try_accept(self, out, t1, h):
        """None if the step's energy is plausible (then ``accept`` keeps it), else why not."""
        qn, vn, _, _, _, Mn, p_support, *_ = out  # Mn: the step's system.Motion or mass matrix
        E = self._energies(qn, vn, mass_velocity(Mn, vn))
        P = self.sysm.load_power(qn, vn, t1) + (0.0 if self.step_work else p_support)
        W = self.W + 0.5 * (self.P + P) * h + (p_support if self.step_work else 0.0)
        gain = (sum(E) - sum(self.E)) - (W - self.W)
        # a spurious root creates energy out of nothing: most of the step's energy flow, and far
        # more than the run's energy so far (measured on a flapping plate pendulum: 9.4 times the
        # scale and all of the flow, against at most 8e-4 and 8 % for the accepted steps); the
        # quadrature of the work at the start of a motion may reach a few per cent of a scale that
        # is still small, but never the flow
        flow = sum(abs(e1 - e0) for e1, e0 in zip(E, self.E)) + abs(W - self.W)
        if not np.isfinite(gain) or (gain > self.s.energy_step_tol * self.scale and gain > 0.5 * flow):
            return (f"the step would create {gain:.3g} J of energy ({gain / max(self.scale, 1e-300):.3g} of the "
                    "energy scale): a spurious solution of the step's equations")
        self._pending = (E, P, W, max(self.scale, self._scale(E, W)))
        return None

    def accept(self):
        self.E, self.P, self.W, self.scale = self._pending

    def balance(self) -> float:
        return (sum(self.E) - self.E0 - self.W) / max(self.scale, 1e-300)

    def state(self) -> np.ndarray:
        return np.array([self.E0, self.Vg0, self.P, self.W, self.scale])

    def restore(self, state, q, v, M):
        self.E = self._energies(q, v, M @ v)
        if state is None:  # a checkpoint without it: balanced at the resumed step
            self.W, self.P = sum(self.E) - self.E0, 0.0
            self.scale = max(self.scale, self._scale(self.E, self.W))
            return
        self.E0, self.Vg0, self.P, self.W, self.scale = (float(x) for x in state)
