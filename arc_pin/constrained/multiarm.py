r"""Several arms rigidly holding one object: the model (8.58)–(8.85) of §8.2 (planar point grasps).

:math:`k` arms (each a :class:`arc_pin.robots.Robot`, base translated by ``bases[i]`` in the world
plane) hold a rigid object by point grasps; the object translates in the :math:`n_0`-dimensional
position space of ``axes`` (no rotation: :math:`J_o = I`, :math:`L_i = I` in (8.58), (8.65)), with mass
:math:`m_0` (point mass at the grasp point, :math:`C_0 = 0`, :math:`G_0 = -m_0 g`). No environment
contact (:math:`n_c = 0`). Then (8.64), (8.70)–(8.72)

.. math::
    A = \begin{bmatrix} I \\ \vdots \\ I\end{bmatrix}\in\mathbb{R}^{n_0k\times n_0},\quad
    A^+ = \tfrac1k[I \cdots I],\quad f_e = A^{+T}F + W f_{int},\quad A^TW = 0,\ W^TW = I,

with :math:`W` constant (for :math:`k = 2`, :math:`W = [I; -I]/\sqrt2`, so
:math:`f_{int} = (f_{e1} - f_{e2})/\sqrt2`: positive along :math:`+x` when arm 1, on the left,
squeezes toward arm 2). With :math:`J = A^+J_e` (8.73), the joint-space equations (8.76)–(8.77) are

.. math::
    M\ddot q + C\dot q + G + D^T f_{int} = u,\quad M = M_m + J^TM_0J,\ C = C_m + J^TM_0\dot J,\
    G = G_m + J^TG_0,\ D = W^TJ_e,

with the constraint :math:`D\dot q = 0` (8.78)–(8.80) and the object position :math:`r_p = x = A^+x_e`
(average of the grasp points), :math:`J_q = [D; J]` (8.81)–(8.82). Premultiplying by
:math:`J_q^{-T}` gives (8.83), in which :math:`f_{int}` enters exactly like :math:`\lambda` in (8.8):
:class:`MultiArmSystem` provides the same quantities as the §8.1
:class:`~arc_pin.constrained.model.ConstrainedModel` (``evaluate`` → a :class:`MultiArmState`,
``regressor`` of Property 6 with :math:`\lambda \to f_{int}`) for :math:`m = n_0(k-1)` force channels.

The true arms and object, integrated as separate bodies held together by the grasps, are the plant
:class:`~arc_pin.constrained.multiarm_plant.MultiArmPlant`; the coordinated law is
:class:`~arc_pin.constrained.coordinated.CoordinatedARC`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from arc_pin._checks import symmetric
from arc_pin.constrained.checks import as_vector
from arc_pin.errors import FrameError, ParameterError, ShapeError

__all__ = ["MultiArmState", "MultiArmSystem", "grasp_matrices"]


def grasp_matrices(k: int, n0: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r""":math:`(A, A^+, W)` of (8.64), (8.70), (8.72) for point grasps, :math:`J_o = L_i = I`."""
    if k < 2 or n0 < 1:
        raise ShapeError(f"need k >= 2 arms and n0 >= 1; got k = {k}, n0 = {n0}")
    A = np.vstack([np.eye(n0)] * k)
    A_pinv = A.T / k
    if k == 2:
        W = np.vstack((np.eye(n0), -np.eye(n0))) / math.sqrt(2.0)
    else:
        import scipy.linalg

        W = scipy.linalg.null_space(A.T)
    return A, A_pinv, W


@dataclass
class MultiArmState:
    r"""Kinematics of the arms at :math:`(q, \dot q)`.

    Attributes:
        q, dq: stacked joint positions/velocities (n_s,).
        x_e: stacked grasp points (n0 k,) [m]; ``Je``, ``dJe``: block-diagonal :math:`J_e`, :math:`\dot J_e`.
        r: :math:`[W^Tx_e; A^+x_e]` (n_s,) — the first m entries are constant on the constraint.
        dr: :math:`J_q\dot q`.
        J, dJ: :math:`A^+J_e`, :math:`A^+\dot J_e` (n0, n_s). D, dD: :math:`W^TJ_e`, :math:`W^T\dot J_e`.
        Jq, dJq, Jq_inv: :math:`[D; J]`, its derivative and inverse (n_s, n_s).
    """

    q: np.ndarray
    dq: np.ndarray
    x_e: np.ndarray
    Je: np.ndarray
    dJe: np.ndarray
    r: np.ndarray
    dr: np.ndarray
    J: np.ndarray
    dJ: np.ndarray
    D: np.ndarray
    Jq: np.ndarray
    dJq: np.ndarray
    Jq_inv: np.ndarray


class MultiArmSystem:
    r"""The arms and the object of §8.2 (kinematics, dynamics (8.76) and the Property-6 regressor).

    Args:
        robots: the :math:`k` arms (``Robot``), each non-redundant in the plane (nv = n0).
        bases: base translations (k, n0) [m] in the world axes.
        object_mass: :math:`m_0` [kg] of the object (used by :meth:`dynamics`).
        spaces: ``None`` or one ``ParameterSpace`` per arm; the regressor's
            :math:`\theta = [\theta_1; \dots; \theta_k; m_0]`.
        axes: world axes of the plane (default x-y).
        frame: grasp frame of every arm (default each robot's ``tip_frame``).
    """

    def __init__(self, robots, bases, object_mass: float, spaces=None, *, axes=(0, 1), frame=None):
        self.robots = list(robots)
        self.k = len(self.robots)
        self.axes = [int(a) for a in axes]
        self.n0 = n0 = len(self.axes)
        b = np.asarray(bases, dtype=float)
        if b.shape != (self.k, n0) or not np.all(np.isfinite(b)):
            raise ShapeError(f"bases must be a finite ({self.k}, {n0}) array [m]; got {b.shape}")
        self.bases = b
        if not (math.isfinite(object_mass) and object_mass >= 0):
            raise ParameterError(f"object_mass must be finite and >= 0 [kg]; got {object_mass}")
        self.object_mass = float(object_mass)
        self.models = [r.model for r in self.robots]
        self.datas = [m.createData() for m in self.models]
        self.nvs = [m.nv for m in self.models]
        if any(nv != n0 for nv in self.nvs):
            raise ShapeError(f"each arm must be non-redundant in the plane: nv = n0 = {n0}; got {self.nvs}")
        self.ns = sum(self.nvs)
        self.m = n0 * (self.k - 1)
        self.fids = []
        for r, m in zip(self.robots, self.models, strict=True):
            f = frame or r.tip_frame
            if f is None or not m.existFrame(f):
                raise FrameError(f"frame {f!r} not in model {r.name!r}")
            self.fids.append(m.getFrameId(f))
        self.A, self.A_pinv, self.W = grasp_matrices(self.k, n0)
        g = np.asarray(self.models[0].gravity.linear)[self.axes]
        self.g = g.copy()
        self.spaces = None if spaces is None else list(spaces)
        if self.spaces is not None and len(self.spaces) != self.k:
            raise ShapeError(f"need one parameter space per arm ({self.k}); got {len(self.spaces)}")
        self._sl = np.cumsum([0] + self.nvs)

    @property
    def p(self) -> int:
        r"""Length of :math:`\theta = [\theta_1; \dots; \theta_k; m_0]`."""
        if self.spaces is None:
            return 1
        return sum(s.p for s in self.spaces) + 1

    def arm_slice(self, i: int) -> slice:
        """The entries of arm ``i`` in a stacked joint vector."""
        return slice(int(self._sl[i]), int(self._sl[i + 1]))

    def split(self, v) -> list[np.ndarray]:
        """The per-arm blocks of a stacked joint vector."""
        return [v[self._sl[i] : self._sl[i + 1]] for i in range(self.k)]

    def grasp_points(self, q) -> np.ndarray:
        """Stacked world grasp points :math:`x_e` (n0 k,) [m]."""
        out = []
        for i, (m, d, qi) in enumerate(zip(self.models, self.datas, self.split(q), strict=True)):
            pin.framesForwardKinematics(m, d, qi)
            out.append(d.oMf[self.fids[i]].translation[self.axes] + self.bases[i])
        return np.concatenate(out)

    def arm_kinematics(self, q, dq):
        """Per arm: grasp point (n0,), Jacobian (n0, n_i), Jacobian derivative (n0, n_i)."""
        res = []
        for i, (m, d, qi, vi) in enumerate(
            zip(self.models, self.datas, self.split(q), self.split(dq), strict=True)
        ):
            pin.computeJointJacobiansTimeVariation(m, d, qi, vi)
            pin.updateFramePlacements(m, d)
            Ji = pin.getFrameJacobian(m, d, self.fids[i], pin.LOCAL_WORLD_ALIGNED)[self.axes]
            dJi = pin.getFrameJacobianTimeVariation(m, d, self.fids[i], pin.LOCAL_WORLD_ALIGNED)[self.axes]
            res.append((d.oMf[self.fids[i]].translation[self.axes] + self.bases[i], Ji.copy(), dJi.copy()))
        return res

    def evaluate(self, q, dq, *, check: bool = True) -> MultiArmState:
        r"""Kinematics of (8.73)–(8.82) at :math:`(q, \dot q)`."""
        if check:
            q, dq = as_vector(q, self.ns, "q"), as_vector(dq, self.ns, "dq")
        kin = self.arm_kinematics(q, dq)
        n0, k, ns = self.n0, self.k, self.ns
        Je = np.zeros((n0 * k, ns))
        dJe = np.zeros((n0 * k, ns))
        for i, (_, Ji, dJi) in enumerate(kin):
            Je[n0 * i : n0 * (i + 1), self._sl[i] : self._sl[i + 1]] = Ji
            dJe[n0 * i : n0 * (i + 1), self._sl[i] : self._sl[i + 1]] = dJi
        x_e = np.concatenate([x for x, _, _ in kin])
        J, dJ = self.A_pinv @ Je, self.A_pinv @ dJe
        D, dD = self.W.T @ Je, self.W.T @ dJe
        Jq = np.vstack((D, J))
        dJq = np.vstack((dD, dJ))
        try:
            Jq_inv = np.linalg.inv(Jq)
        except np.linalg.LinAlgError:
            raise ParameterError(f"J_q = [D; J] is singular at q = {q.tolist()} (8.82)") from None
        return MultiArmState(
            q=q,
            dq=dq,
            x_e=x_e,
            Je=Je,
            dJe=dJe,
            r=np.concatenate((self.W.T @ x_e, self.A_pinv @ x_e)),
            dr=Jq @ dq,
            J=J,
            dJ=dJ,
            D=D,
            Jq=Jq,
            dJq=dJq,
            Jq_inv=Jq_inv,
        )

    def dynamics(self, s: MultiArmState):
        r""":math:`(M, C, G)` of (8.77) with the robots' own inertias and ``object_mass``."""
        ns = self.ns
        M = np.zeros((ns, ns))
        C = np.zeros((ns, ns))
        G = np.zeros(ns)
        for i, (m, d, qi, vi) in enumerate(
            zip(self.models, self.datas, self.split(s.q), self.split(s.dq), strict=True)
        ):
            sl = slice(self._sl[i], self._sl[i + 1])
            M[sl, sl] = symmetric(pin.crba(m, d, qi))
            C[sl, sl] = pin.computeCoriolisMatrix(m, d, qi, vi)
            G[sl] = pin.computeGeneralizedGravity(m, d, qi)
        m0 = self.object_mass
        M += m0 * s.J.T @ s.J
        C += m0 * s.J.T @ s.dJ
        G += -m0 * s.J.T @ self.g
        return M, C, G

    def joint_regressor(self, s: MultiArmState, dqr, ddqr):
        r""":math:`M\ddot q_r + C\dot q_r + G = f_0 + Y\theta` with :math:`\theta = [\theta_1;\dots; m_0]`."""
        if self.spaces is None:
            raise ParameterError("the regressor needs one parameter space per arm (spaces=...)")
        f0 = np.zeros(self.ns)
        Y = np.zeros((self.ns, self.p))
        col = 0
        for i, sp in enumerate(self.spaces):
            sl = slice(self._sl[i], self._sl[i + 1])
            fi, Yi = sp.regressor(
                self.models[i], self.datas[i], s.q[sl], s.dq[sl], dqr[sl], ddqr[sl], check=False
            )
            f0[sl] = fi
            Y[sl, col : col + sp.p] = Yi
            col += sp.p
        Y[:, -1] = s.J.T @ (s.J @ ddqr + s.dJ @ dqr - self.g)
        return f0, Y

    def task_joint(self, s: MultiArmState, a, b):
        r"""The task-space regressor :math:`M_ra + C_rb + G_r = f + Y\theta`.

        Computed as :math:`J_q^{-T}(M\ddot q_r + C\dot q_r + G)` with :math:`\dot q_r = J_q^{-1}b`,
        :math:`\ddot q_r = J_q^{-1}(a - \dot J_q\dot q_r)`.
        """
        dqr = s.Jq_inv @ b
        ddqr = s.Jq_inv @ (a - s.dJq @ dqr)
        f0, Y = self.joint_regressor(s, dqr, ddqr)
        return s.Jq_inv.T @ f0, s.Jq_inv.T @ Y

    def regressor(self, s: MultiArmState, z_r, z_v, f_int, K_f, G_f):
        r"""Property 6 (8.13) with :math:`\lambda \to f_{int}` ((8.86)): :math:`(f_c, Y_c)`.

        .. math::
            f_c + Y_c\theta = H z_v + C_h z_r + G_r + B_m f_{int},\quad
            H_{11} = (I + G_f)K_f^{-1},\ B_m = -[0; M_{21}K_f].

        Args:
            s: the state (:meth:`evaluate`).
            z_r: :math:`[z_{fr}; z_{pr}]` (n_s,).
            z_v: :math:`[z_{vf}; z_{vp}]` (n_s,).
            f_int: internal force (m,) [N].
            K_f: diagonal of :math:`K_f` (m,).
            G_f: diagonal of :math:`G_f` (m,).
        """
        m = self.m
        a1 = np.concatenate((np.zeros(m), z_v[m:]))
        b1 = np.concatenate((np.zeros(m), z_r[m:]))
        a2 = np.concatenate((z_v[:m] - K_f * f_int, z_v[m:]))
        f1, Y1 = self.task_joint(s, a1, b1)
        f2, Y2 = self.task_joint(s, a2, z_r)
        fc = np.concatenate((f1[:m] + (1.0 + G_f) / K_f * z_v[:m], f2[m:]))
        return fc, np.vstack((Y1[:m], Y2[m:]))

    def configuration(self, x, q_guess, *, tol: float = 1e-12) -> np.ndarray:
        """Joint positions with every grasp point at the object position ``x`` (n0,) [m] (Newton)."""
        x = as_vector(x, self.n0, "x")
        q = as_vector(q_guess, self.ns, "q_guess").copy()
        for _ in range(50):
            s = self.evaluate(q, np.zeros(self.ns), check=False)
            err = s.x_e - self.A @ x
            if np.linalg.norm(err) < tol:
                return q
            q = q - np.linalg.solve(s.Je, err)
        raise ParameterError(
            f"inverse kinematics did not converge to x = {x.tolist()} (residual {np.linalg.norm(err):.3g} m)"
        )
