r"""The constrained robot in task coordinates: (8.5)–(8.13) of §8.1.1.

The robot (8.1) :math:`M\ddot q + C\dot q + G + \tilde f + J^T F = u` touches a rigid surface
:math:`\Phi(x) = 0` (see :mod:`arc_pin.constrained.surface`). With the task coordinates (8.5)

.. math::
    r = \begin{bmatrix} r_f \\ r_p \end{bmatrix} = \begin{bmatrix}\Phi(x) \\ \psi(x)\end{bmatrix},
    \qquad \dot r = J_x\dot x = J_q\dot q, \qquad J_q = J_x(x(q))\,J(q) \quad (8.6)\text{–}(8.7)

premultiplying (8.1) by :math:`J_q^{-T}` gives (8.8)

.. math::
    M_r\ddot r + C_r\dot r + G_r + B_0\lambda + \tilde f_r = u_r, \quad
    M_r = J_q^{-T} M J_q^{-1},\ C_r = J_q^{-T}(C - M J_q^{-1}\dot J_q)J_q^{-1},\ G_r = J_q^{-T} G,

with :math:`B_0 = [I_m; 0] + B`, :math:`B = J_x^{-T}L^T` the friction (8.4), :math:`u_r = J_q^{-T}u`.
For the design, (8.11)–(8.12) rewrite it with :math:`v = [K_f\lambda; \ddot r_p]`:

.. math::
    H v + C_h\dot r + G_r + B_m\lambda + \tilde f_r = u_r + \bar G_f\lambda, \quad
    H = \begin{bmatrix} (I_m + G_f)K_f^{-1} & M_{12} \\ M_{21} & M_{22}\end{bmatrix},\
    C_h = \begin{bmatrix} 0 & C_{12} \\ C_{21} & C_{22}\end{bmatrix},\
    \bar G_f = \begin{bmatrix} G_f \\ 0 \end{bmatrix},\
    B_m = B - \begin{bmatrix} 0 \\ M_{21}K_f\end{bmatrix}.

Property 4: :math:`H` is s.p.d. for small :math:`K_f`; Property 5: :math:`\dot H - 2C_h` is skew;
Property 6 (8.13): :math:`H z_v + C_h z_r + G_r + B_m\lambda = f_c + Y_c\theta_c`, linear in
:math:`\theta_c = [\theta; \mu]` (``tests/constrained/test_model.py`` checks all three).

Friction (8.3)–(8.4): :math:`F_t = L^T\lambda` with :math:`L^T = -\mu\,\hat d`, :math:`\hat d` the unit
direction of the end-effector's tangential velocity. With :math:`\lambda < 0` (pushing) the force the
robot exerts on the surface points along the motion, so the reaction on the robot opposes it; (8.57)
is the planar case :math:`\hat d = \mathrm{sgn}(\dot r_p)[\cos\vartheta_s; -\sin\vartheta_s]`. Only one
surface (:math:`m = 1`) is modelled; the position space must have the robot's dimension (non-redundant).

How :math:`Y_c` is computed [derived]: for any :math:`a, b`,
:math:`M_r a + C_r b + G_r = J_q^{-T}(M\ddot q_r + C(q,\dot q)\dot q_r + G)` with
:math:`\dot q_r = J_q^{-1}b`, :math:`\ddot q_r = J_q^{-1}(a - \dot J_q\dot q_r)`, and the joint-space
expression is the ParameterSpace regressor :math:`f_0 + Y\theta` (7.2). The force rows of Property 6
are those of :math:`(a, b) = ([0; z_{vp}], [0; z_{pr}])` plus :math:`(I_m + G_f)K_f^{-1}z_{vf}`, the
motion rows those of :math:`(a, b) = ([z_{vf} - K_f\lambda; z_{vp}], [z_{fr}; z_{pr}])`: two regressor
calls, exact to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from arc_pin._checks import symmetric
from arc_pin.constrained.checks import as_vector, gain_scalar
from arc_pin.constrained.surface import Surface
from arc_pin.errors import FrameError, ParameterError, ShapeError
from arc_pin.parameters import ParameterSpace

__all__ = ["TaskState", "TaskSpace", "ConstrainedModel", "friction_direction", "robot_with_parameters"]


def friction_direction(v_t: np.ndarray, smoothing: float = 0.0) -> np.ndarray:
    r"""Unit direction of the tangential velocity, :math:`\hat d = v_t/\lVert v_t\rVert` (8.57's sgn).

    With ``smoothing`` :math:`v_s > 0` [m/s] the sign is replaced by
    :math:`\hat d = v_t/\lVert v_t\rVert\,\tanh(\lVert v_t\rVert/v_s)` (continuous through reversals);
    with :math:`v_s = 0` the exact sign, and :math:`\hat d = 0` at :math:`v_t = 0`.
    """
    n = float(np.linalg.norm(v_t))
    if n == 0.0:
        return np.zeros_like(v_t)
    if smoothing > 0.0:
        return v_t * (np.tanh(n / smoothing) / n)
    return v_t / n


def robot_with_parameters(robot, space: ParameterSpace, theta):
    r"""A copy of ``robot`` whose inertias and armature are :math:`\phi = \phi_0 + P\theta`.

    Used to build the *true* plant of §8.1.3 (:math:`\theta = [p_1, p_2, p_3]` of (7.80)). The lumped
    parameters need not be physically consistent per body (Pinocchio's CRBA does not require it);
    :math:`M(q)` is what matters and it equals (7.80) at :math:`\theta`.
    """
    phi = space.phi(theta)
    out = robot.copy()
    model = out.model
    nb = model.njoints - 1
    for i in range(nb):
        model.inertias[i + 1] = pin.Inertia.FromDynamicParameters(phi[10 * i : 10 * i + 10])
    k = 10 * nb
    model.armature = phi[k : k + model.nv].copy()
    return out


@dataclass
class TaskState:
    r"""Kinematic quantities at one state :math:`(q, \dot q)` (8.5)–(8.7).

    Attributes:
        x, dx: end-effector position [m] and velocity [m/s] (n0,).
        J, dJ: :math:`\partial x/\partial q` and its time derivative (n0, n).
        phi: :math:`\Phi(x)` [m]; D: :math:`\nabla\Phi` (n0,); D_hess: :math:`\nabla^2\Phi` (n0, n0).
        r, dr: task coordinates :math:`[r_f; r_p]` [m] and :math:`\dot r = J_q\dot q` [m/s] (n,).
        Jx, dJx: :math:`J_x = [D; J_{xp}]` and its time derivative (n, n0).
        Jq, dJq: :math:`J_q = J_x J` and :math:`\dot J_q = \dot J_x J + J_x\dot J` (n, n).
        Jq_inv: :math:`J_q^{-1}`; Jx_invT: :math:`J_x^{-T}`.
        v_t: tangential end-effector velocity :math:`\dot x - D(D^T\dot x)/\lVert D\rVert^2` [m/s].
        drift: :math:`\dot J\dot q` [m/s²] (classical acceleration of the tip at zero :math:`\ddot q`).
    """

    q: np.ndarray
    dq: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    J: np.ndarray
    dJ: np.ndarray
    phi: float
    D: np.ndarray
    D_hess: np.ndarray
    r: np.ndarray
    dr: np.ndarray
    Jx: np.ndarray
    dJx: np.ndarray
    Jq: np.ndarray
    dJq: np.ndarray
    Jq_inv: np.ndarray
    Jx_invT: np.ndarray
    v_t: np.ndarray
    drift: np.ndarray


class TaskSpace:
    r"""Task coordinates :math:`r = [\Phi(x); \psi(x)]` of a robot frame against a surface (8.5)–(8.7).

    Kinematics from Pinocchio: ``computeFrameJacobian`` and ``getFrameJacobianTimeVariation`` in
    ``LOCAL_WORLD_ALIGNED`` (whose linear rows are the exact time derivative of the positional
    Jacobian), restricted to the world ``axes`` the surface lives in.

    Args:
        robot: an :class:`arc_pin.robots.Robot` (only its kinematics are used).
        surface: a :class:`~arc_pin.constrained.surface.Surface` with ``dim == robot.nv``.
        frame: end-effector frame (default ``robot.tip_frame``).
        axes: world axes of the position space, e.g. ``(0, 1)`` for the x-y plane of a SCARA.
    """

    def __init__(self, robot, surface: Surface, *, frame: str | None = None, axes=(0, 1)):
        self.model = robot.model
        self.data = self.model.createData()
        self.nv = self.model.nv
        self.surface = surface
        self.axes = tuple(int(a) for a in axes)
        if len(self.axes) != surface.dim or any(a not in (0, 1, 2) for a in self.axes):
            raise ShapeError(
                f"axes must be {surface.dim} distinct world axes in (0, 1, 2) for a surface of "
                f"dimension {surface.dim}; got {axes}"
            )
        if surface.dim != self.nv:
            raise ShapeError(
                f"the constrained model needs a non-redundant arm: surface dimension "
                f"{surface.dim} must equal nv = {self.nv} (8.1)"
            )
        self.frame = frame or robot.tip_frame
        if self.frame is None or not self.model.existFrame(self.frame):
            raise FrameError(
                f"frame {self.frame!r} not in model; expected one of "
                f"{[f.name for f in self.model.frames][:12]}"
            )
        self.fid = self.model.getFrameId(self.frame)

    def position(self, q) -> np.ndarray:
        """End-effector position x(q) [m] in the surface's axes."""
        q = as_vector(q, self.model.nq, "q")
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.fid].translation[list(self.axes)].copy()

    def evaluate(self, q, dq, *, check: bool = True) -> TaskState:
        r"""All the kinematic quantities of (8.5)–(8.7) at :math:`(q, \dot q)`."""
        if check:
            q = as_vector(q, self.model.nq, "q")
            dq = as_vector(dq, self.nv, "dq")
        m, d, ax = self.model, self.data, list(self.axes)
        pin.computeJointJacobiansTimeVariation(m, d, q, dq)  # also forward kinematics at (q, dq)
        pin.updateFramePlacements(m, d)
        J = pin.getFrameJacobian(m, d, self.fid, pin.LOCAL_WORLD_ALIGNED)[ax]
        dJ = pin.getFrameJacobianTimeVariation(m, d, self.fid, pin.LOCAL_WORLD_ALIGNED)[ax]
        x = d.oMf[self.fid].translation[ax].copy()
        dx = J @ dq
        phi, D, Dh = self.surface.phi_terms(x)
        psi, Jp, Jph = self.surface.psi_terms(x)
        Jx = np.vstack((D[None, :], Jp))
        dJx = np.vstack(((Dh @ dx)[None, :], Jph @ dx))
        Jq = Jx @ J
        dJq = dJx @ J + Jx @ dJ
        try:
            Jq_inv = np.linalg.inv(Jq)
            Jx_invT = np.linalg.inv(Jx).T
        except np.linalg.LinAlgError:
            raise ParameterError(
                f"J_q is singular at q = {q.tolist()} (outside the workspace Omega_q of (8.1))"
            ) from None
        cond = np.abs(Jq).sum(axis=0).max() * np.abs(Jq_inv).sum(axis=0).max()  # 1-norm condition number
        if not cond < 1e8:
            raise ParameterError(
                f"J_q is near-singular (cond_1 {cond:.3g}) at q = {q.tolist()}; "
                "the constrained model needs J_q nonsingular (8.1)"
            )
        v_t = dx - D * (D @ dx) / (D @ D)
        return TaskState(
            q=q,
            dq=dq,
            x=x,
            dx=dx,
            J=J,
            dJ=dJ,
            phi=float(phi),
            D=D,
            D_hess=Dh,
            r=np.concatenate(([phi], psi)),
            dr=Jq @ dq,
            Jx=Jx,
            dJx=dJx,
            Jq=Jq,
            dJq=dJq,
            Jq_inv=Jq_inv,
            Jx_invT=Jx_invT,
            v_t=v_t,
            drift=dJ @ dq,
        )

    def configuration(self, r_p, q_guess, *, tol: float = 1e-12, max_iter: int = 50) -> np.ndarray:
        r"""Joint positions with the end-effector on the surface at :math:`r_p` (Newton on :math:`x(q)`)."""
        target = self.surface.point(r_p)
        q = as_vector(q_guess, self.model.nq, "q_guess").copy()
        for _ in range(max_iter):
            err = self.position(q) - target
            if np.linalg.norm(err) < tol:
                return q
            J = pin.computeFrameJacobian(self.model, self.data, q, self.fid, pin.LOCAL_WORLD_ALIGNED)
            q = q - np.linalg.solve(J[list(self.axes)], err)
        raise ParameterError(
            f"inverse kinematics did not converge to the surface point {target.tolist()} "
            f"(residual {np.linalg.norm(err):.3g} m); start from a closer q_guess"
        )


class ConstrainedModel:
    r"""The transformed constrained model (8.8)–(8.13) for a robot model and a surface.

    Args:
        robot: a :class:`arc_pin.robots.Robot`; its inertias give :math:`M, C, G` in
            :meth:`task_dynamics` and :meth:`transformed` (the controller's regressor uses ``space``).
        surface: the rigid surface.
        space: the uncertain robot parameters θ (e.g. ``make_parameter_space(robot, "scara_p",
            include_friction=False)``); :math:`\theta_c = [\theta; \mu]`.
        K_f: :math:`K_f = \mathrm{diag}\{k_{fi}\} > 0` (m,) [m/(N·s)] of (8.11).
        G_f: :math:`G_f = \mathrm{diag}\{g_{fi}\} \ge 0` (m,), the proportional force gain.
        frame, axes: see :class:`TaskSpace`.
        friction_smoothing: :math:`v_s` [m/s] of :func:`friction_direction` (0 = exact sign, (8.57)).
    """

    m = 1

    def __init__(
        self,
        robot,
        surface: Surface,
        space: ParameterSpace | None = None,
        *,
        K_f=0.02,
        G_f=0.0,
        frame: str | None = None,
        axes=(0, 1),
        friction_smoothing: float = 0.0,
    ):
        self.robot = robot
        self.kin = TaskSpace(robot, surface, frame=frame, axes=axes)
        self.model = robot.model
        self.data = self.model.createData()
        self.nv = self.model.nv
        self.space = space
        self.K_f = np.array([gain_scalar("K_f [m/(N·s)] (8.11)", K_f)])
        self.G_f = np.array([gain_scalar("G_f (8.11)", G_f, strict=False)])
        if not (np.isfinite(friction_smoothing) and friction_smoothing >= 0):
            raise ParameterError(f"friction_smoothing must be >= 0 [m/s]; got {friction_smoothing}")
        self.friction_smoothing = float(friction_smoothing)
        if space is not None and (space.nv != self.nv or space.nb != self.model.njoints - 1):
            raise ShapeError(f"parameter space is for nv={space.nv}, nb={space.nb}; robot has nv={self.nv}")

    @property
    def p(self) -> int:
        r"""Length of :math:`\theta_c = [\theta; \mu]`."""
        return (self.space.p if self.space is not None else 0) + 1

    # --- dynamics of the given robot model -------------------------------------------------------
    def task_dynamics(self, q, dq, state: TaskState | None = None):
        r""":math:`(M_r, C_r, G_r)` of (8.8).

        From Pinocchio's ``crba``, ``computeCoriolisMatrix`` and ``computeGeneralizedGravity``.
        """
        s = state if state is not None else self.kin.evaluate(q, dq)
        m, d = self.model, self.data
        M = pin.crba(m, d, s.q)
        M = symmetric(M)
        C = pin.computeCoriolisMatrix(m, d, s.q, s.dq)
        G = pin.computeGeneralizedGravity(m, d, s.q)
        Ji, JiT = s.Jq_inv, s.Jq_inv.T
        Mr = JiT @ M @ Ji
        Cr = JiT @ (C - M @ Ji @ s.dJq) @ Ji
        return Mr, Cr, JiT @ G

    def transformed(self, q, dq, state: TaskState | None = None):
        r""":math:`(H, C_h, G_r, \bar G_f, B'_m)` of (8.11)–(8.12); :math:`B_m = B + B'_m`."""
        Mr, Cr, Gr = self.task_dynamics(q, dq, state)
        Kf, Gf = np.diag(self.K_f), np.diag(self.G_f)
        H = Mr.copy()
        H[:1, :1] = (np.eye(1) + Gf) @ np.linalg.inv(Kf)
        Ch = Cr.copy()
        Ch[:1, :1] = 0.0
        Gbar = np.vstack((Gf, np.zeros((self.nv - 1, 1))))
        Bpm = np.vstack((np.zeros((1, 1)), -Mr[1:, :1] @ Kf))
        return H, Ch, Gr, Gbar, Bpm

    def friction_column(self, state: TaskState, smoothing: float | None = None) -> np.ndarray:
        r""":math:`B/\mu = -J_x^{-T}\hat d` (n, 1): friction (8.4) in task space per unit :math:`\mu`."""
        vs = self.friction_smoothing if smoothing is None else smoothing
        return -(state.Jx_invT @ friction_direction(state.v_t, vs))[:, None]

    # --- Property 6 -------------------------------------------------------------------------------
    def regressor(self, q, dq, z_r, z_v, lam, state: TaskState | None = None):
        r"""Property 6 (8.13): the regressor :math:`(f_c, Y_c)` linear in :math:`\theta_c`.

        .. math::
            f_c + Y_c\theta_c = H z_v + C_h z_r + G_r + B_m\lambda .

        Args:
            q: joint positions [rad].
            dq: joint velocities [rad/s].
            z_r: :math:`[z_{fr}; z_{pr}]` (n,) (8.23).
            z_v: :math:`[z_{vf}; z_{vp}]` (n,) (8.23).
            lam: :math:`\lambda` (1,) [N].
            state: a ready :class:`TaskState` at (q, dq) (saves a kinematics pass).

        Returns:
            ``f_c`` (n,) and ``Y_c`` (n, p + 1), columns :math:`[\theta; \mu]`.
        """
        if self.space is None:
            raise ParameterError("regressor needs the parameter space (ConstrainedModel(..., space=...))")
        s = state if state is not None else self.kin.evaluate(q, dq)
        n = self.nv
        z_r = as_vector(z_r, n, "z_r")
        z_v = as_vector(z_v, n, "z_v")
        lam = as_vector(lam, 1, "lambda")
        Kf = self.K_f
        Ji, JiT = s.Jq_inv, s.Jq_inv.T

        def joint(a, b):
            dqr = Ji @ b
            ddqr = Ji @ (a - s.dJq @ dqr)
            f0, Y = self.space.regressor(self.model, self.data, s.q, s.dq, dqr, ddqr, check=False)
            return JiT @ f0, JiT @ Y

        a1 = np.concatenate(([0.0], z_v[1:]))
        b1 = np.concatenate(([0.0], z_r[1:]))
        a2 = np.concatenate((z_v[:1] - Kf * lam, z_v[1:]))
        f1, Y1 = joint(a1, b1)
        f2, Y2 = joint(a2, z_r)
        fc = np.concatenate((f1[:1] + (1.0 + self.G_f) / Kf * z_v[:1], f2[1:]))
        Yth = np.vstack((Y1[:1], Y2[1:]))
        Ymu = self.friction_column(s) * lam[0]
        return fc, np.hstack((Yth, Ymu))
