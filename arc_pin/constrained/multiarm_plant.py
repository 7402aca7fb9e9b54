r"""The plant of §8.2: the true arms and the object held together by rigid point grasps.

The arms (joint space, Pinocchio) and the object (a point mass :math:`m_0` in the plane of
``axes``) are integrated as separate bodies; the grasp constraints :math:`x_{ei}(q_i) = x` are
enforced by their multipliers, the grasp forces :math:`f_{ei}` (force of arm :math:`i` on the
object), from a KKT system with Baumgarte stabilization (rate :math:`\omega_B`):

.. math::
    M_m\ddot q + h_m + J_e^Tf_e = u,\quad m_0\ddot x - A^Tf_e = m_0 g,\quad
    J_e\ddot q - A\ddot x = -\dot J_e\dot q - 2\omega_B(\dot x_e - A\dot x) - \omega_B^2(x_e - Ax).

A wrist force sensor measures :math:`f_{ei}`; the controller is given the internal force
:math:`f_{int} = W^Tf_e` (8.72). The model quantities (:math:`A, A^+, W`, kinematics) are those of
:class:`~arc_pin.constrained.multiarm.MultiArmSystem`.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from arc_pin._checks import effort_limits, symmetric
from arc_pin.constrained.checks import as_vector
from arc_pin.constrained.multiarm import MultiArmSystem
from arc_pin.errors import ParameterError
from arc_pin.protocols import Measurement
from arc_pin.simulation.integrators import arm_state_add, rk4

__all__ = ["MultiArmPlant"]


class MultiArmPlant:
    r"""The true arms and object, held together by the rigid grasps (KKT, Baumgarte rate ``baumgarte``).

    .. math::
        M_m\ddot q + h_m + J_e^Tf_e = u,\quad m_0\ddot x - A^Tf_e = m_0 g,\quad
        J_e\ddot q - A\ddot x = -\dot J_e\dot q - 2\omega_B(\dot x_e - A\dot x) - \omega_B^2(x_e - Ax).

    Args:
        system: a :class:`MultiArmSystem` of the *true* arms and object mass.
        baumgarte: :math:`\omega_B > 0` [rad/s].
        force_noise_std: Gaussian noise [N] on the measured grasp forces (seeded).
        seed: noise seed.
        saturate: clip each arm's torque to its ``effort_limit``.

    A :class:`~arc_pin.protocols.Plant` (``reset`` before use): it measures the arms'
    :math:`(q, \dot q)` and the internal force :math:`f_{int} = W^Tf_e` of the wrist sensors' grasp
    forces (under the torque held on the previous period); ``record`` adds the object's position
    error against an :class:`~arc_pin.constrained.coordinated.ObjectTrajectory`.
    """

    def __init__(
        self,
        system: MultiArmSystem,
        *,
        baumgarte: float = 100.0,
        force_noise_std: float = 0.0,
        seed=0,
        saturate: bool = True,
    ):
        self.system = system
        if not (math.isfinite(baumgarte) and baumgarte > 0):
            raise ParameterError(f"baumgarte must be > 0 [rad/s]; got {baumgarte}")
        self.baumgarte = float(baumgarte)
        if not (math.isfinite(force_noise_std) and force_noise_std >= 0):
            raise ParameterError(f"force_noise_std must be >= 0 [N]; got {force_noise_std}")
        self.force_noise_std = float(force_noise_std)
        self.rng = np.random.default_rng(seed)
        self.nu = self.nv = system.ns
        self.saturate_enabled = bool(saturate)
        self.effort_limit = np.concatenate([effort_limits(r.effort_limit) for r in system.robots])
        self._add = arm_state_add(system.models, n_extra=system.n0)
        z = np.zeros(system.ns)
        self._q, self._dq, self._u = z, z, z
        self._x = self._dx = np.zeros(system.n0)
        self._t = 0.0
        self._ev: dict | None = None

    def evaluate(self, q, dq, x, dx, u) -> dict:
        r"""Accelerations and grasp forces: ``ddq`` (n_s,), ``ddx`` (n0,), ``f_e`` (n0 k,) [N]."""
        sy = self.system
        ns, n0, k = sy.ns, sy.n0, sy.k
        kin = sy.arm_kinematics(q, dq)
        Mm = np.zeros((ns, ns))
        h = np.zeros(ns)
        Je = np.zeros((n0 * k, ns))
        drift = np.zeros(n0 * k)
        for i, (m, d, qi, vi) in enumerate(zip(sy.models, sy.datas, sy.split(q), sy.split(dq), strict=True)):
            sl = sy.arm_slice(i)
            Mm[sl, sl] = symmetric(pin.crba(m, d, qi))
            h[sl] = pin.nonLinearEffects(m, d, qi, vi)
            Je[n0 * i : n0 * (i + 1), sl] = kin[i][1]
            drift[n0 * i : n0 * (i + 1)] = kin[i][2] @ vi
        x_e = np.concatenate([c[0] for c in kin])
        dx_e = Je @ dq
        A, m0, w = sy.A, sy.object_mass, self.baumgarte
        N = ns + n0 + n0 * k
        K = np.zeros((N, N))
        K[:ns, :ns] = Mm
        K[:ns, ns + n0 :] = Je.T
        K[ns : ns + n0, ns : ns + n0] = m0 * np.eye(n0)
        K[ns : ns + n0, ns + n0 :] = -A.T
        K[ns + n0 :, :ns] = Je
        K[ns + n0 :, ns : ns + n0] = -A
        rhs = np.concatenate((u - h, m0 * sy.g, -drift - 2 * w * (dx_e - A @ dx) - w * w * (x_e - A @ x)))
        sol = np.linalg.solve(K, rhs)
        return {"ddq": sol[:ns], "ddx": sol[ns : ns + n0], "f_e": sol[ns + n0 :], "x_e": x_e}

    def measure_grasp(self, f_e) -> np.ndarray:
        """Measured grasp forces (wrist sensors) with seeded noise."""
        if self.force_noise_std > 0:
            return f_e + self.rng.normal(0.0, self.force_noise_std, f_e.shape)
        return np.array(f_e, dtype=float)

    def advance(self, q, dq, x, dx, u, dt: float):
        """``(q, dq, x, dx)`` after one RK4 step of ``dt`` [s] with ``u`` held (``pin.integrate`` per arm)."""
        ns, n0 = self.system.ns, self.system.n0

        def f(tt: float, X: np.ndarray) -> np.ndarray:
            qq, xx = X[:ns], X[ns : ns + n0]
            vv, dxx = X[ns + n0 : 2 * ns + n0], X[2 * ns + n0 :]
            e = self.evaluate(qq, vv, xx, dxx, u)
            return np.concatenate((vv, dxx, e["ddq"], e["ddx"]))

        X = rk4(f, 0.0, np.concatenate((q, x, dq, dx)), dt, self._add)
        return X[:ns], X[ns + n0 : 2 * ns + n0], X[ns : ns + n0], X[2 * ns + n0 :]

    # -- the Plant protocol -------------------------------------------------------------------------
    def reset(self, t0: float, state0: object = None) -> None:
        r"""Time ``t0`` [s] and the arms' stacked ``state0 = (q, dq)`` (or ``q``); the object rides along.

        The object starts at the grasp position :math:`x(0) = A^+x_e(q_0)` with the velocity
        :math:`A^+J_e\dot q_0` (at rest for :math:`\dot q_0 = 0`, the default); the torque held
        before the first sample is zero.
        """
        sy = self.system
        if isinstance(state0, tuple) and len(state0) == 2:
            q0, dq0 = state0
        else:
            q0, dq0 = state0, None
        q = as_vector(q0, sy.ns, "q0").copy()
        dq = np.zeros(sy.ns) if dq0 is None else as_vector(dq0, sy.ns, "dq0").copy()
        s0 = sy.evaluate(q, dq)
        self._q, self._dq = q, dq
        self._x, self._dx = sy.A_pinv @ s0.x_e, s0.J @ dq
        self._u = np.zeros(sy.ns)
        self._t = float(t0)
        self._ev = None

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """``clip(u, -effort_limit, effort_limit)`` [N·m] per arm (``u`` itself with ``saturate=False``)."""
        return np.clip(u, -self.effort_limit, self.effort_limit) if self.saturate_enabled else u

    def step(self, t: float, u: np.ndarray, dt: float) -> None:
        """Integrate over ``[t, t + dt]`` with the applied torques ``u`` [N·m] held."""
        self._q, self._dq, self._x, self._dx = self.advance(self._q, self._dq, self._x, self._dx, u, dt)
        self._u, self._t, self._ev = u, t + dt, None

    def measure(self) -> Measurement:
        r"""``(q, dq, f_int)``: the arms' state and :math:`f_{int} = W^Tf_e` of the measured grasp forces."""
        ev = self._ev = self.evaluate(self._q, self._dq, self._x, self._dx, self._u)
        f_int = self.system.W.T @ self.measure_grasp(ev["f_e"])
        return Measurement(self._q.copy(), self._dq.copy(), f_int)

    @property
    def state(self) -> np.ndarray:
        """The true state ``[q, x, dq, dx]`` (arms and object) as a flat copy."""
        return np.concatenate((self._q, self._x, self._dq, self._dx))

    def record(self, t: float, y: Measurement, trajectory) -> dict:
        """``f_int``, ``f_intd``, ``e_f`` [N], ``e_p`` [m], ``x`` (object) [m], ``grasp_gap`` [m] at ``t``."""
        sy = self.system
        ev = (
            self._ev if self._ev is not None else self.evaluate(self._q, self._dq, self._x, self._dx, self._u)
        )
        r_pd = np.atleast_1d(trajectory.motion(t)[0])
        f_d = np.atleast_1d(trajectory.force(t))
        x_obj = sy.A_pinv @ ev["x_e"]
        return {
            "f_int": y.force,
            "f_intd": f_d,
            "e_f": y.force - f_d,
            "e_p": x_obj - r_pd,
            "x": self._x,
            "grasp_gap": [np.abs(ev["x_e"] - sy.A @ self._x).max()],
        }

    def describe(self) -> dict:
        """JSON-able settings (for the result's ``meta``)."""
        return {
            "experiment": "multiarm",
            "object_mass": self.system.object_mass,
            "baumgarte": self.baumgarte,
            "k": self.system.k,
            "saturate": self.saturate_enabled,
        }
