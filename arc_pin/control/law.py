r"""The chapter-7 law, once: an immutable :class:`LawSpec`, an explicit :class:`LawState`, one step.

One control period of :class:`~arc_pin.control.controller.ARCController` (see its module docstring
for the math) is

1. :func:`reference`: the errors :math:`\dot e, e`, :math:`x_\sigma = [z; e]` and every linear
   signal :math:`y = H w` of the dynamic sliding mode (7.5)–(7.12) with :math:`w = [\dot e; z; e]`:
   :math:`\sigma`, the linear feedback :math:`K_\sigma\sigma + K_x x_\sigma` and, for ``"actual"``
   compensation, :math:`\dot q_r, \ddot q_r` (7.6) and the polarization of the Slotine–Li regressor;
2. the regressor (Python: Pinocchio, or any user callable) for ``"actual"`` compensation;
3. :func:`torque`: the model compensation :math:`f_0 + Y\hat\theta_\pi` (7.17)/(7.34) with
   :math:`\hat\theta_\pi` of (3.54) when selected, the bound :math:`h_s = h_f + \lVert|Y|\theta_M\rVert`
   (7.16)/(7.33), the feedback (with the gain law (7.54)), :math:`-\gamma_5\lVert x_\sigma\rVert^2\sigma`,
   :math:`f_c` (7.48), the robust term (7.19)/(7.20)/(7.22), the torque check and limit; then the
   advance of the states to :math:`t_{k+1}`: the exact ZOH of the compensator, the forward-Euler
   step of :math:`\hat\theta` clipped onto :math:`\bar\Omega_\theta` (the discrete (7.28)), the
   forward-Euler step of the gains (7.55)/(7.66).

Every formula is a plain array function of the part's module (:mod:`~arc_pin.control.projection`,
:mod:`~arc_pin.control.robust`, :mod:`~arc_pin.control.gains`, :mod:`~arc_pin.control.sliding`,
:func:`arc_pin.parameters.map_columns`); the functions here only compose them.
:func:`arc_pin._jit.jit` compiles all of them with numba when it is installed, and Python runs the
same source otherwise. The part classes (``BoxProjection``, ``ModifiedBoundaryLayer``,
``GainAdaptation``, ...) call the same functions.

A compiled call pays about 45 ns per array argument, so the constants of a law travel as one flat
array (:attr:`LawSpec.blob`) and the state as another (:attr:`LawState.x`); :func:`spec_views` and
:func:`state_views` cut them into the named arrays from the sizes in :attr:`LawSpec.codes`, in
compiled code and in Python alike (the one definition of the layout). The rows of ``box``
(:math:`p`-vectors) and ``joint`` (:math:`n`-vectors) and the entries of ``scalars`` are named by
the constants below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arc_pin._jit import absmatvec, clip, dot, jit, matvec, rmatvec, view2d
from arc_pin.control.gains import gain_feedback, gain_step
from arc_pin.control.projection import box_clip, smooth_project
from arc_pin.control.robust import boundary_layer, modified_boundary_layer, tanh_robust
from arc_pin.control.sliding import sliding_errors, sliding_signals, zoh_advance
from arc_pin.dynamics import polarize
from arc_pin.parameters import map_columns

__all__ = [
    "LawSpec",
    "LawState",
    "reference",
    "torque",
    "torque_sl",
    "step",
    "sample_layout",
    "with_layout",
    "desired_sample",
    "desired_rows",
    "h_theta",
    "spec_views",
    "state_views",
]

# --- codes --------------------------------------------------------------------------------------------
COMPENSATIONS = ("none", "actual", "desired")
ADAPTATIONS = ("off", "projection", "smooth", "gradient")
ROBUST_TERMS = ("none", "modified", "boundary_layer", "tanh")
NONE, ACTUAL, DESIRED = 0, 1, 2
OFF, PROJECTION, SMOOTH, GRADIENT = 0, 1, 2, 3
R_NONE, R_MODIFIED, R_BOUNDARY_LAYER, R_TANH = 0, 1, 2, 3
#: entries of LawSpec.codes: the parts, then the sizes n, n_c, p, rows of H, size of T
C_COMP, C_ADAPT, C_ROBUST, C_GAINS, C_FC_HAT, C_N, C_NC, C_P, C_NH, C_NT = range(10)
#: the length of LawSpec.codes (a regressor layout may follow it, :func:`with_layout`)
N_CODES = 10
#: rows of LawSpec.box, each (p,)
LOWER, UPPER, EPS_THETA, THETA_M, DT_GAMMA = range(5)
#: rows of LawSpec.joint, each (n,)
F_C, TORQUE_LIMIT, TANH_EPS, K0, RATE_K, LEAK_K, FC0, RATE_FC, LEAK_FC, NEG_TORQUE_LIMIT = range(10)
JOINT_ROWS = 10
#: entries of LawSpec.scalars (GAMMA5_0 .. LEAK_GAMMA5 consecutive: the ``g5`` of gain_step)
H_F, GAMMA5, DELTA, EPS1, EPS2, BETA1, DT, GAMMA5_0, RATE_GAMMA5, LEAK_GAMMA5 = range(10)
#: entries of LawState.scalars
XS2, H_S = 0, 1
#: rows of LawState.ref, each (n,)
DQR, DDQR, U_POL, W_POL = range(4)


def sample_layout(n: int, p: int, desired: bool) -> tuple[int, int, int, int]:
    r"""Offsets in one cached sample of the desired trajectory: ``(o_Y, o_f0, o_h, o_YG)``.

    A sample is ``[q_d, \dot q_d, \ddot q_d]`` (3n,), followed for ``"desired"`` compensation by
    :math:`Y(q_d, \dot q_d, \dot q_d, \ddot q_d)` (n·p, row-major), :math:`f_0` (n),
    :math:`h_\theta` (1) and :math:`\Delta T\,\Gamma Y^T` (p·n, row-major) (7.36).
    """
    o = 3 * n
    if not desired:
        return o, o, o, o
    return o, o + n * p, o + n * p + n, o + n * p + n + 1


@jit
def _offsets(codes):
    """Ends of the views of :func:`spec_views` in ``blob``; the last + 10 is the law's own length."""
    n, nc, p, nh, nt = codes[C_N], codes[C_NC], codes[C_P], codes[C_NH], codes[C_NT]
    o1 = nh * (2 * n + nc)
    o2 = o1 + nc * (nc + n)
    o3 = o2 + 5 * p
    o4 = o3 + JOINT_ROWS * n
    o5 = o4 + n * n
    return o1, o2, o3, o4, o5, o5 + nt * nt


@jit
def spec_views(codes, blob):
    """``(H, ABd, box, joint, Ks, T, scalars)``: the constants of a law, as views of ``blob``."""
    n, nc, p, nh, nt = codes[C_N], codes[C_NC], codes[C_P], codes[C_NH], codes[C_NT]
    o1, o2, o3, o4, o5, o6 = _offsets(codes)
    return (
        view2d(blob[:o1], nh, 2 * n + nc),
        view2d(blob[o1:o2], nc, nc + n),
        view2d(blob[o2:o3], 5, p),
        view2d(blob[o3:o4], JOINT_ROWS, n),
        view2d(blob[o4:o5], n, n),
        view2d(blob[o5:o6], nt, nt),
        blob[o6 : o6 + 10],
    )


def with_layout(spec: LawSpec, ints: np.ndarray, floats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(codes, blob)`` of ``spec`` followed by a packed regressor layout (read-only copies).

    The arguments :func:`torque_sl` reads the layout from (``codes[N_CODES:]`` and the floats after
    the law's own), so that the fused step passes two arrays fewer (a compiled call pays per array).
    """
    codes = np.concatenate((spec.codes, ints)).astype(np.int64)
    blob = np.concatenate((spec.blob, floats))
    codes.setflags(write=False)
    blob.setflags(write=False)
    return codes, blob


@jit
def state_views(codes, x):
    """``(w, theta, gains, y, ref, scalars)``: the state of a law, as views of ``x``."""
    n, nc, p, nh = codes[C_N], codes[C_NC], codes[C_P], codes[C_NH]
    o1 = 2 * n + nc
    o2 = o1 + p
    o3 = o2 + 2 * n + 1
    o4 = o3 + nh
    o5 = o4 + 4 * n
    return x[:o1], x[o1:o2], x[o2:o3], x[o3:o4], view2d(x[o4:o5], 4, n), x[o5 : o5 + 2]


@dataclass(frozen=True, eq=False)
class LawSpec:
    r"""Which parts and which gains: everything constant of one chapter-7 law (read-only arrays).

    Build it with :meth:`of`; the compiled step reads ``codes`` and ``blob``, Python reads the
    named views below (the same memory).

    Attributes:
        codes: int64 ``[compensation, adaptation, robust, gains adapted (0/1), f_c adapted (0/1),
            n, n_c, p, rows of H, size of T]`` with the indices of :data:`COMPENSATIONS`,
            :data:`ADAPTATIONS`, :data:`ROBUST_TERMS`.
        blob: every constant array, flat, in the order of :func:`spec_views`:
        H: (2n or 4n, 2n + nc) rows :math:`\sigma = [I | C_z | D_z]w`; the linear feedback
            :math:`K_\sigma\sigma + K_x x_\sigma` (without :math:`K_\sigma` when the gains are
            adapted); for ``"actual"``: :math:`y_z = [0 | C_z | D_z]w` and
            :math:`\dot y_z = [D_z | C_zA_z | C_zB_z]w` (so :math:`\dot q_r = \dot q_d - y_z`,
            :math:`\ddot q_r = \ddot q_d - \dot y_z`).
        ABd: (nc, nc + n) :math:`[A_d | B_d]`, the exact ZOH of (7.5) over :math:`\Delta T`.
        box: (5, p) rows :data:`LOWER`, :data:`UPPER`, :data:`EPS_THETA`, :data:`THETA_M`
            (:math:`\theta_{max} - \theta_{min} + \varepsilon_\theta`, (7.15)), :data:`DT_GAMMA`.
        joint: (10, n) rows :data:`F_C` (7.48), :data:`TORQUE_LIMIT` (inf = none), :data:`TANH_EPS`
            (7.20), the gain law's :data:`K0`, :data:`RATE_K`, :data:`LEAK_K`, :data:`FC0`,
            :data:`RATE_FC`, :data:`LEAK_FC` (7.55)/(7.66), and :data:`NEG_TORQUE_LIMIT` (the clip's
            lower bound, stored so that the step allocates no array for it).
        Ks: (n, n) :math:`K_s` of (7.22) (zeros otherwise).
        T: the gain shape's square root (n, n), or (0, 0) for diagonal gains.
        scalars: (10,) :data:`H_F` [N·m], :data:`GAMMA5`, :data:`DELTA`, :data:`EPS1`, :data:`EPS2`,
            :data:`BETA1`, :data:`DT` [s], :data:`GAMMA5_0`, :data:`RATE_GAMMA5`, :data:`LEAK_GAMMA5`.
    """

    codes: np.ndarray
    blob: np.ndarray

    @classmethod
    def of(cls, parts: tuple[int, int, int, int, int], H, ABd, box, joint, Ks, T, scalars) -> LawSpec:
        """Pack the parts' codes and the arrays (in the order of :func:`spec_views`)."""
        n, p = joint.shape[1], box.shape[1]
        codes = np.array([*parts, n, ABd.shape[0], p, H.shape[0], T.shape[0]], dtype=np.int64)
        arrays = (H, ABd, box, joint, Ks, T, scalars)
        blob = np.concatenate([np.asarray(a, dtype=float).reshape(-1) for a in arrays])
        spec = cls(codes, blob)
        for a, v in zip(arrays, spec_views(codes, blob), strict=True):
            if np.shape(a) != v.shape:
                raise ValueError(
                    f"LawSpec: an array of shape {np.shape(a)} does not fit the layout {v.shape}"
                )
        return spec

    def __post_init__(self):
        self.codes.setflags(write=False)
        self.blob.setflags(write=False)

    @property
    def n(self) -> int:
        """Joints."""
        return int(self.codes[C_N])

    @property
    def nc(self) -> int:
        """Compensator order."""
        return int(self.codes[C_NC])

    @property
    def p(self) -> int:
        """Uncertain parameters."""
        return int(self.codes[C_P])

    @property
    def compensation(self) -> str:
        """``"none"``, ``"actual"`` or ``"desired"``."""
        return COMPENSATIONS[int(self.codes[C_COMP])]

    @property
    def adaptation(self) -> str:
        """``"off"``, ``"projection"``, ``"smooth"`` or ``"gradient"``."""
        return ADAPTATIONS[int(self.codes[C_ADAPT])]

    def views(self) -> tuple[np.ndarray, ...]:
        """``(H, ABd, box, joint, Ks, T, scalars)`` (read-only views of :attr:`blob`)."""
        return spec_views(self.codes, self.blob)

    @property
    def H(self) -> np.ndarray:
        """The linear signals of the sliding mode (see the class docstring)."""
        return self.views()[0]


class LawState:
    r"""The controller's mutable state: one flat array ``x`` and its named views (written in place).

    Attributes:
        x: every state, flat, in the order of :func:`state_views`:
        w: :math:`[\dot e; z; e]` (2n + nc): after a step, :math:`z` is already :math:`z_{k+1}`.
        theta: :math:`\hat\theta` (p) (raw, before the smooth projection).
        gains: ``[theta_K (n); gamma5_hat; f_c hat (n)]`` (2n + 1) of (7.55)/(7.66).
        y: :math:`H w` of the last step; ``y[:n]`` is its :math:`\sigma`.
        ref: (4, n) rows :math:`\dot q_r`, :math:`\ddot q_r` and the polarization ``u, w``.
        scalars: ``[||x_sigma||^2, h_s]`` of the last step.
    """

    def __init__(self, spec: LawSpec):
        c = spec.codes
        n, nc, p, nh = (int(c[k]) for k in (C_N, C_NC, C_P, C_NH))
        self.x = np.zeros((2 * n + nc) + p + (2 * n + 1) + nh + 4 * n + 2)
        self.w, self.theta, self.gains, self.y, self.ref, self.scalars = state_views(c, self.x)


# --- the model compensation, one pass over Y ------------------------------------------------------------
@jit
def h_theta(Y, theta_M):
    r""":math:`h_\theta = \lVert\,|Y|\,\theta_M\rVert` (7.14)/(7.32).

    A bound on :math:`\lVert Y\tilde\theta_\pi\rVert`, valid for every
    :math:`\hat\theta_\pi \in \hat\Omega_\theta`; equal to (7.15) for p = 1.
    """
    hv = absmatvec(Y, theta_M, np.empty(Y.shape[0]))
    return math.sqrt(dot(hv, hv))


@jit
def desired_sample(qd, dqd, ddqd, Y, f0, theta_M, dt_gamma, bound, out):
    r"""One cached sample of :func:`sample_layout` for ``"desired"`` compensation, written into ``out``.

    ``[q_d, \dot q_d, \ddot q_d, Y, f_0, h_\theta, \Delta T\,\Gamma Y^T]`` with
    :math:`Y = Y(q_d, \dot q_d, \dot q_d, \ddot q_d)` (n, p) (7.32), :math:`h_\theta` of
    :func:`h_theta` when ``bound`` (else 0) and ``dt_gamma`` the diagonal of :math:`\Delta T\,\Gamma`
    (7.36). Returns whether ``Y`` and ``f0`` are finite. The lazy cache and the whole-grid
    precompute both call it, so their samples are equal bit for bit.
    """
    n, p = Y.shape
    out[:n] = qd
    out[n : 2 * n] = dqd
    out[2 * n : 3 * n] = ddqd
    o = 3 * n
    view2d(out[o : o + n * p], n, p)[:] = Y
    o += n * p
    out[o : o + n] = f0
    o += n
    finite = np.isfinite(out[3 * n : o]).all()
    out[o] = h_theta(Y, theta_M) if bound and finite else 0.0
    o += 1
    view2d(out[o : o + p * n], p, n)[:] = dt_gamma.reshape((p, 1)) * Y.T
    return finite


@jit
def desired_rows(qd, dqd, ddqd, Ysl, ints, floats, theta_M, dt_gamma, bound, out):
    r""":func:`desired_sample` of m grid points in one call, (f_0, Y) formed from Pinocchio's regressor.

    Row k: :math:`(f_0, Y)` = :func:`~arc_pin.parameters.map_columns` of
    :math:`Y_{SL} = Y(q_d, \dot q_d, \ddot q_d)` = ``Ysl[k]`` (n, 10 nb) with the parameter space's
    packed layout ``(ints, floats)`` (:meth:`~arc_pin.parameters.layout.RegressorLayout.args`),
    then :func:`desired_sample` into ``out[k]``: what the space's regressor and
    :func:`desired_sample` give point by point (for :math:`\dot q_r = \dot q = \dot q_d` the
    Slotine–Li regressor is that one call, :func:`arc_pin.dynamics.slotine_li_regressor`). ``qd``,
    ``dqd``, ``ddqd`` are (m, n). Returns the first row whose Y or f0 is not finite, else −1.
    """
    for k in range(qd.shape[0]):
        f0, Y = map_columns(Ysl[k], dqd[k], ddqd[k], ints, floats)
        if not desired_sample(qd[k], dqd[k], ddqd[k], Y, f0, theta_M, dt_gamma, bound, out[k]):
            return k
    return -1


@jit
def compensation(Y, theta_pi, f0, lin, theta_M, sigma, u, tau, bound, adapt):
    r"""Model compensation (7.17)/(7.34), its bound (7.14) and the adaptation function (7.24).

    Writes :math:`u = f_0 + Y\hat\theta_\pi - \text{lin}` and, when ``adapt``,
    :math:`\tau = Y^T\sigma`; returns :math:`h_\theta = \lVert\,|Y|\,\theta_M\rVert` when
    ``bound`` (a valid :math:`h_\theta \ge \lVert Y\tilde\theta_\pi\rVert` for every
    :math:`\hat\theta_\pi \in \hat\Omega_\theta`, equal to (7.15) for p = 1), else 0.
    """
    matvec(Y, theta_pi, u)
    u += f0
    u -= lin
    if adapt:
        rmatvec(Y, sigma, tau)
    if not bound:
        return 0.0
    return h_theta(Y, theta_M)


# --- the step ------------------------------------------------------------------------------------------
@jit
def reference(codes, blob, x, q, dq, tr):
    r"""Part 1 of a step: errors into ``w``, :math:`y = Hw`, :math:`\dot q_r, \ddot q_r` (7.6) into ``ref``.

    Returns 0, or 1 when q or q̇ is not finite (nothing else is touched then).
    """
    nh, m = codes[C_NH], 2 * codes[C_N] + codes[C_NC]
    H = view2d(blob[: nh * m], nh, m)  # the first view of spec_views
    w, _, _, y, ref, st = state_views(codes, x)
    n = q.shape[0]
    xs2, de2 = sliding_errors(w, q, dq, tr[:n], tr[n : 2 * n])
    if not math.isfinite(xs2 + de2):  # NaN or inf in q or dq (z is finite)
        return 1
    st[XS2] = xs2
    sliding_signals(H, w, y)
    if codes[C_COMP] == ACTUAL:  # the reference (7.6) and the regressor's polarization
        dqr = ref[DQR]
        np.subtract(tr[n : 2 * n], y[2 * n : 3 * n], dqr)
        np.subtract(tr[2 * n : 3 * n], y[3 * n : 4 * n], ref[DDQR])
        polarize(dq, dqr, ref[U_POL], ref[W_POL])
    return 0


@jit
def torque(codes, blob, x, dq, tr, Y, f0, u):
    r"""Part 2 of a step: the torque ``u`` of the law, then the states advance by one period.

    ``Y`` (n, p) and ``f0`` (n,) are the regressor at the actual state for ``"actual"``
    compensation (ignored otherwise). Returns 0, or 2 when the torque is not finite (then no state
    has advanced).
    """
    _, ABd, box, joint, Ks, T, sc = spec_views(codes, blob)
    w, th, gx, y, _, st = state_views(codes, x)
    return _torque(codes, ABd, box, joint, Ks, T, sc, w, th, gx, y, st, dq, tr, Y, f0, u)


@jit
def _torque(codes, ABd, box, joint, Ks, T, sc, w, th, gx, y, st, dq, tr, Y, f0, u):
    """:func:`torque` on the views of the spec and the state."""
    n = dq.shape[0]
    p = th.shape[0]
    comp = codes[C_COMP]
    adapt = codes[C_ADAPT]
    rob = codes[C_ROBUST]
    sigma = y[:n]
    lin = y[n : 2 * n]
    xs2 = st[XS2]
    th_pi = smooth_project(th, box[LOWER], box[UPPER], box[EPS_THETA]) if adapt == SMOOTH else th
    # model compensation f0 + Y theta_pi (7.17) / (7.34), and h_theta >= ||Y theta_tilde|| (7.14)
    h_th = 0.0
    tau = np.empty(p)
    if comp == DESIRED:  # Y(qd, ...), f0 and h_theta cached with the sample (7.32)
        oY, of0, oh = 3 * n, 3 * n + n * p, 3 * n + n * p + n
        Yd = view2d(tr[oY:of0], n, p)
        compensation(Yd, th_pi, tr[of0:oh], lin, box[THETA_M], sigma, u, tau, False, False)
        h_th = tr[oh]
    elif comp == ACTUAL:
        bound = rob != R_NONE
        h_th = compensation(Y, th_pi, f0, lin, box[THETA_M], sigma, u, tau, bound, adapt != OFF)
    else:
        np.negative(lin, u)
    # feedback: -K_sigma sigma (adapted (7.54)), -gamma5 ||x_sigma||^2 sigma, f_c (7.48)
    g5 = sc[GAMMA5]
    if codes[C_GAINS]:
        u -= gain_feedback(gx, sigma, T)
        g5 = gx[n]
        if codes[C_FC_HAT]:
            u += gx[n + 1 :]
    if g5 != 0.0:
        u -= (g5 * xs2) * sigma
    u += joint[F_C]
    # robust term (7.19)/(7.20)/(7.22) with h_s = h_f + h_theta (7.16)/(7.33)
    h_s = sc[H_F] + h_th
    if rob == R_MODIFIED:
        u += modified_boundary_layer(sigma, h_s, Ks, sc[DELTA], sc[EPS1], sc[EPS2])
    elif rob == R_BOUNDARY_LAYER:
        u += boundary_layer(sigma, h_s, sc[DELTA], sc[BETA1])
    elif rob == R_TANH:
        u += tanh_robust(sigma, h_s, joint[TANH_EPS])
    if not math.isfinite(dot(u, u)):
        return 2
    clip(u, joint[NEG_TORQUE_LIMIT], joint[TORQUE_LIMIT], u)
    # --- advance the states to t + dt ---
    zoh_advance(w, ABd)
    if adapt != OFF:
        if comp == DESIRED:  # dt Gamma Y^T(qd, ...) sigma, cached (7.36)
            oG = 3 * n + n * p + n + 1
            th -= matvec(view2d(tr[oG : oG + p * n], p, n), sigma, tau)
        else:  # dt Gamma Y^T sigma (7.24)
            np.multiply(tau, box[DT_GAMMA], tau)
            th -= tau
        if adapt == PROJECTION:  # discrete (7.28): clip onto the closed box
            box_clip(th, box[LOWER], box[UPPER], th)
    if codes[C_GAINS]:
        fc_rows = n if codes[C_FC_HAT] else 0
        gain_step(
            gx,
            sigma,
            xs2,
            sc[DT],
            T,
            joint[K0],
            joint[RATE_K],
            joint[LEAK_K],
            sc[GAMMA5_0 : LEAK_GAMMA5 + 1],
            joint[FC0, :fc_rows],
            joint[RATE_FC, :fc_rows],
            joint[LEAK_FC, :fc_rows],
        )
    st[H_S] = h_s
    return 0


@jit
def torque_sl(codes, blob, x, dq, tr, Ya, Yb, u):
    r""":func:`torque` with :math:`(f_0, Y)` formed from Pinocchio's two regressors of the polarization.

    :math:`Y_{SL} = Y(q, u, \ddot q_r) - Y^0(q, w, 0)` (:func:`arc_pin.dynamics.slotine_li_regressor`),
    then :func:`arc_pin.parameters.map_columns` with the packed layout that follows the law in
    ``codes`` and ``blob`` (:func:`with_layout`). ``Ya`` is overwritten by :math:`Y_{SL}` (both are
    fresh arrays of the two calls).
    """
    _, ABd, box, joint, Ks, T, sc = spec_views(codes, blob)
    w, th, gx, y, ref, st = state_views(codes, x)
    Ya -= Yb  # in place, no temporary
    f0, Y = map_columns(Ya, ref[DQR], ref[DDQR], codes[N_CODES:], blob[_offsets(codes)[5] + 10 :])
    return _torque(codes, ABd, box, joint, Ks, T, sc, w, th, gx, y, st, dq, tr, Y, f0, u)


@jit
def step(codes, blob, x, q, dq, tr, u):
    """A whole step when no regressor is called in it (``"none"`` or ``"desired"`` compensation)."""
    status = reference(codes, blob, x, q, dq, tr)
    if status:
        return status
    n = q.shape[0]
    return torque(codes, blob, x, dq, tr, np.zeros((n, 0)), np.zeros(n), u)
