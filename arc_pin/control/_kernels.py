r"""Optional compiled (numba) kernels for :meth:`~arc_pin.control.controller.ARCController.step`.

After the Pinocchio calls, one control period of the chapter-7 law is about thirty tiny NumPy
operations on vectors of length :math:`n` and :math:`p`; each costs 0.3–1 µs of interpreter and
dispatch overhead, far more than its arithmetic. These kernels fuse that arithmetic into one
(``"none"`` / ``"desired"`` compensation) or two (``"actual"``: before and after the regressor)
compiled calls:

* the sliding variable and every linear signal, :math:`y = H w` with
  :math:`w = [\dot e;\ z;\ e]` (:math:`\sigma`, :math:`K_\sigma\sigma + K_x x_\sigma (+K_s\sigma)`,
  :math:`\dot q_r`, :math:`\ddot q_r`, (7.5)–(7.12));
* the model compensation :math:`f_0 + Y\hat\theta_\pi` ((7.17)/(7.34)), with :math:`\hat\theta_\pi`
  the smooth projection (3.54) when selected, and the bound
  :math:`h_s = h_f + \lVert\,|Y|\theta_M\rVert` ((7.16)/(7.33));
* the feedback :math:`-K_\sigma\sigma - K_x x_\sigma - \gamma_5\lVert x_\sigma\rVert^2\sigma`, NPID's
  :math:`f_c` (7.48), the gain laws (7.55)/(7.66);
* the robust terms (7.19), (7.20), (7.22);
* the state update: exact ZOH of the compensator, forward Euler of :math:`\hat\theta` with the clip
  onto :math:`\bar\Omega_\theta` (the discrete (7.28)), forward Euler of the gains.

The kernels write the same formulas as the NumPy path of the controller, term by term, but sums
of products (matrix-vector products, norms) are accumulated in another order than BLAS's, and
LLVM may reassociate floating-point sums (``fastmath={"reassoc"}``, which lets it vectorize them;
NaN and inf are not assumed away, so the finiteness checks hold). The two paths therefore agree
to rounding, not bit for bit: ``tests/control/test_kernels.py`` checks 1e-12 on rollouts of every
preset (the differences seen are 1e-13 and below, relative).

Hot loops index *views* (``_v``) with ``range`` indices: indexing the flat array with a computed
offset makes numba emit a negative-index fix-up that keeps LLVM from vectorizing (3× slower).

Everything lives in one flat float64 array built by :func:`build` from a configured controller:
``ws`` = [int64 header ``ic`` (sizes, switches, offsets, stored bit for bit), constants, states,
scratch], so that a call unboxes few arguments (numba's dispatch costs about 0.07 µs per array
argument).

This module imports numba; :mod:`arc_pin.control.controller` imports it only when numba is
installed (the ``fast`` extra) and the environment variable ``ARC_PIN_NO_NUMBA`` is not set to a
non-empty value other than ``0``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# --- ic layout: sizes and switches ---------------------------------------------------------------
N, NC, P, M, NH = 0, 1, 2, 3, 4
COMP, ADAPT, ROB, GA, ADAPT_FC, HAS_FC, HAS_LIM, CHECK_OUT = 5, 6, 7, 8, 9, 10, 11, 12
REGMODE, HAS_PHI0, HAS_ARM, HAS_VISC, HAS_COUL, RR0, RR1, HAS_ROBUST = 13, 14, 15, 16, 17, 18, 19, 20
# --- ic layout: offsets into ws ------------------------------------------------------------------
OH, OABD, OLO, OUP, ODTG, OTHM, OKS, OEPS, OLIM, OFC, OT = 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31
OK0, ORATEK, OLEAKK, OFC0, ORATEFC, OLEAKFC, OSEPS, OPHI0, OARM, OVISC, OCOUL, OPRR = range(32, 44)
OSC, OW, OTH, OY, ODQR, ODDQR, OUH, OWH, OYB, OTHP, OTMP, OTMP2 = range(44, 56)
OHH, OTAU, OGX = 56, 57, 58
N_IC = 59
# --- scalars at ws[ic[OSC] + k] -----------------------------------------------------------------
S_HF, S_G5, S_DELTA, S_EPS1, S_EPS2, S_BETA1, S_DT, S_RG5, S_LG5, S_G50, S_XS2, S_HS = range(12)
N_SC = 12

#: LLVM may reassociate sums (vectorized dot products); no assumption on NaN/inf, so the
#: finiteness checks stay valid
_FM = {"reassoc"}

#: compensation, adaptation, robust and gain-law codes
COMP_CODES = {"none": 0, "actual": 1, "desired": 2}
ADAPT_CODES = {"off": 0, "projection": 1, "smooth": 2, "gradient": 3}
ROB_NONE, ROB_MODIFIED, ROB_BL, ROB_TANH = 0, 1, 2, 3
REG_GENERIC, REG_IDENTITY, REG_PRODUCT = 0, 1, 2


@njit(cache=True, nogil=True, fastmath=_FM)
def _v(ws, ic, slot, size):
    """The view ws[ic[slot]:ic[slot] + size] (indexing a view by a range index lets LLVM vectorize)."""
    o = ic[slot]
    return ws[o : o + size]


@njit(cache=True, nogil=True, fastmath=_FM)
def _prologue_impl(ws, ic, q, dq, tr):
    n = ic[N]
    nc = ic[NC]
    m = ic[M]
    nh = ic[NH]
    w = _v(ws, ic, OW, m)
    qd = tr[:n]
    dqd = tr[n : 2 * n]
    de2 = 0.0
    for i in range(n):
        a = dq[i] - dqd[i]
        w[i] = a
        de2 += a * a
        w[n + nc + i] = q[i] - qd[i]
    xs2 = 0.0
    for i in range(n, m):
        xs2 += w[i] * w[i]
    if not math.isfinite(xs2 + de2):
        return 1
    ws[ic[OSC] + S_XS2] = xs2
    H = _v(ws, ic, OH, nh * m).reshape((nh, m))
    y = _v(ws, ic, OY, nh)
    for r in range(nh):  # y = H w
        s = 0.0
        for c in range(m):
            s += H[r, c] * w[c]
        y[r] = s
    if ic[COMP] == 1:
        dqr = _v(ws, ic, ODQR, n)
        ddqr = _v(ws, ic, ODDQR, n)
        uh = _v(ws, ic, OUH, n)
        wh = _v(ws, ic, OWH, n)
        for i in range(n):
            dqr[i] = dqd[i] - y[2 * n + i]
            ddqr[i] = tr[2 * n + i] - y[3 * n + i]
            uh[i] = (dq[i] + dqr[i]) * 0.5  # the polarization of slotine_li_regressor
            wh[i] = uh[i] - dqr[i]
    return 0


@njit(cache=True, nogil=True, fastmath=_FM)
def _matvec(A, x, out):
    for r in range(A.shape[0]):
        s = 0.0
        for c in range(A.shape[1]):
            s += A[r, c] * x[c]
        out[r] = s


@njit(cache=True, nogil=True, fastmath=_FM)
def _theta_pi(ws, ic, p):
    """θπ: the smooth projection π(θ̂) (3.54) into ws[OTHP], or θ̂ itself (a view)."""
    th = _v(ws, ic, OTH, p)
    if ic[ADAPT] != 2:
        return th
    out = _v(ws, ic, OTHP, p)
    lo = _v(ws, ic, OLO, p)
    up = _v(ws, ic, OUP, p)
    e = _v(ws, ic, OSEPS, p)
    for j in range(p):
        x = th[j]
        if x > up[j]:
            x = up[j] - e[j] * math.expm1(-(x - up[j]) / e[j])
        elif x < lo[j]:
            x = lo[j] + e[j] * math.expm1((x - lo[j]) / e[j])
        out[j] = x
    return out


@njit(cache=True, nogil=True, fastmath=_FM)
def _actual_model(ws, ic, Ya, Yb, sub, u):
    """Model part of (7.17): u = f0 + Y θπ − linear feedback, τ = Yᵀσ into ws[OTAU]; returns h_θ.

    ``Y = Ya - Yb`` when ``sub`` (the polarization, no copy), else ``Y = Ya``; f0 is in ws[OTMP].
    """
    n = ic[N]
    p = ic[P]
    y = _v(ws, ic, OY, 2 * n)
    th = _theta_pi(ws, ic, p)
    f0 = _v(ws, ic, OTMP, n)
    tau = _v(ws, ic, OTAU, p)
    thm = _v(ws, ic, OTHM, p)
    # one pass over Y: the row sums Y θπ and |Y| θ_M, and τ = Yᵀσ accumulated row by row
    for j in range(p):
        tau[j] = 0.0
    h2 = 0.0
    for i in range(n):
        s = 0.0
        h = 0.0
        si = y[i]
        if sub:
            for j in range(p):
                yij = Ya[i, j] - Yb[i, j]
                s += yij * th[j]
                h += abs(yij) * thm[j]
                tau[j] += yij * si
        else:
            for j in range(p):
                yij = Ya[i, j]
                s += yij * th[j]
                h += abs(yij) * thm[j]
                tau[j] += yij * si
        u[i] = (s + f0[i]) - y[n + i]
        h2 += h * h
    return math.sqrt(h2) if ic[HAS_ROBUST] else 0.0


@njit(cache=True, nogil=True, fastmath=_FM)
def _fused_regressor(ws, ic, dq, Ya, Yb):
    """f0 (n,) into ws[OTMP] and, for the product mode, Y (n, p) into ws[OYB] (returned)."""
    n = ic[N]
    p = ic[P]
    nk = Ya.shape[1]
    Y = _v(ws, ic, OYB, n * p).reshape((n, p))
    if ic[REGMODE] != REG_IDENTITY:  # identity: Y = Ya - Yb is formed on the fly
        nrr = ic[RR1]
        rr = _v(ws, ic, RR0, nrr)  # rows of P used (column indices of Y_SL)
        P_rr = _v(ws, ic, OPRR, nrr * p).reshape((nrr, p))
        for i in range(n):
            for j in range(p):
                Y[i, j] = 0.0
            for kk in range(nrr):
                k = int(rr[kk])
                ysl = Ya[i, k] - Yb[i, k]
                for j in range(p):
                    Y[i, j] += ysl * P_rr[kk, j]
    # f0 = Y_SL phi0_rb + armature ddqr + viscous dq + Coulomb sign(dq) (ParameterSpace.regressor)
    phi0 = _v(ws, ic, OPHI0, nk if ic[HAS_PHI0] else 0)
    ddqr = _v(ws, ic, ODDQR, n)
    f0 = _v(ws, ic, OTMP, n)
    arm = _v(ws, ic, OARM, n if ic[HAS_ARM] else 0)
    visc = _v(ws, ic, OVISC, n if ic[HAS_VISC] else 0)
    coul = _v(ws, ic, OCOUL, n if ic[HAS_COUL] else 0)
    for i in range(n):
        f = 0.0
        if ic[HAS_PHI0]:
            for k in range(nk):
                f += (Ya[i, k] - Yb[i, k]) * phi0[k]
        if ic[HAS_ARM]:
            f += arm[i] * ddqr[i]
        if ic[HAS_VISC]:
            f += visc[i] * dq[i]
        if ic[HAS_COUL]:
            v = dq[i]
            sg = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            f += coul[i] * sg
        f0[i] = f
    return Y


@njit(cache=True, nogil=True, fastmath=_FM)
def _desired_model(ws, ic, tr, u):
    """Model part of (7.34): u = [Y | f0](qd, …) [θπ; 1] − linear feedback; returns the cached h_θ."""
    n = ic[N]
    p = ic[P]
    y = _v(ws, ic, OY, 2 * n)
    th = _theta_pi(ws, ic, p)
    o = 3 * n
    Yf = tr[o : o + n * (p + 1)].reshape((n, p + 1))
    for i in range(n):
        s = 0.0
        for j in range(p):
            s += Yf[i, j] * th[j]
        u[i] = (s + Yf[i, p]) - y[n + i]
    return tr[o + n * (p + 1)]


@njit(cache=True, nogil=True, fastmath=_FM)
def _rest(ws, ic, dq, tr, h_th, u):
    """Feedback, gains, robust term, torque limit and the state update (after the model part)."""
    n = ic[N]
    nc = ic[NC]
    p = ic[P]
    sc = ic[OSC]
    comp = ic[COMP]
    adapt = ic[ADAPT]
    xs2 = ws[sc + S_XS2]
    sig = _v(ws, ic, OY, n)
    tmp = _v(ws, ic, OTMP2, max(n, nc))
    ga = ic[GA]
    gx = _v(ws, ic, OGX, 2 * n + 1 if ga else 0)
    # --- feedback, gains, f_c -------------------------------------------------------------------
    if ga != 0:
        if ga == 1:
            for i in range(n):
                u[i] -= gx[i] * sig[i]
        else:
            T = _v(ws, ic, OT, n * n).reshape((n, n))
            for r in range(n):
                s = 0.0
                for c in range(n):
                    s += T[r, c] * sig[c]
                tmp[r] = gx[r] * s
            for r in range(n):
                s = 0.0
                for c in range(n):
                    s += T[r, c] * tmp[c]
                u[r] -= s
        g5 = gx[n]
        if ic[ADAPT_FC]:
            for i in range(n):
                u[i] += gx[n + 1 + i]
    else:
        g5 = ws[sc + S_G5]
    if g5 != 0.0:
        c = g5 * xs2
        for i in range(n):
            u[i] -= c * sig[i]
    if ic[HAS_FC]:
        fc = _v(ws, ic, OFC, n)
        for i in range(n):
            u[i] += fc[i]
    # --- robust term (7.19)/(7.20)/(7.22) with h_s = h_f + h_theta (7.16)/(7.33) -------------------
    h_s = ws[sc + S_HF] + h_th
    rob = ic[ROB]
    if rob != ROB_NONE:
        s2 = 0.0
        for i in range(n):
            s2 += sig[i] * sig[i]
        ns = math.sqrt(s2)
        if rob == ROB_MODIFIED:
            delta = ws[sc + S_DELTA]
            eps1 = ws[sc + S_EPS1]
            if ns > delta / (h_s + eps1):
                ks = tmp[:n]
                _matvec(_v(ws, ic, OKS, n * n).reshape((n, n)), sig, ks)  # Ks sigma
                dh = delta / (h_s + eps1)
                eps2 = ws[sc + S_EPS2]
                for i in range(n):
                    u[i] += ks[i]
                if ns <= dh:
                    for i in range(n):
                        u[i] += -ks[i]
                elif ns <= (1.0 + eps2) * dh:
                    c1 = (ns - dh) / (eps2 * dh)
                    a = -(1.0 - c1)
                    b = c1 * h_s / ns
                    for i in range(n):
                        u[i] += a * ks[i] - b * sig[i]
                else:
                    a = -(h_s / ns)
                    for i in range(n):
                        u[i] += a * sig[i]
        elif rob == ROB_BL:
            a = -(1.0 + ws[sc + S_BETA1] * h_s) * h_s / (ns + ws[sc + S_DELTA])
            for i in range(n):
                u[i] += a * sig[i]
        else:
            e = _v(ws, ic, OEPS, n)
            for i in range(n):
                u[i] += -h_s * math.tanh(h_s * sig[i] / e[i])
    if ic[CHECK_OUT]:
        uu = 0.0
        for i in range(n):
            uu += u[i] * u[i]
        if not math.isfinite(uu):
            return 2
    if ic[HAS_LIM]:
        lim = _v(ws, ic, OLIM, n)
        for i in range(n):
            if u[i] > lim[i]:
                u[i] = lim[i]
            if u[i] < -lim[i]:
                u[i] = -lim[i]
    # --- advance the states to t + dt ---------------------------------------------------------
    if nc:
        w = _v(ws, ic, OW, 2 * n + nc)
        zt = tmp[:nc]
        _matvec(_v(ws, ic, OABD, nc * (nc + n)).reshape((nc, nc + n)), w[n:], zt)  # exact ZOH of (7.5)
        for i in range(nc):
            w[n + i] = zt[i]
    if adapt != 0:
        th = _v(ws, ic, OTH, p)
        if comp == 1:  # dt Gamma Y^T sigma (7.24)
            dtg = _v(ws, ic, ODTG, p)
            tau = _v(ws, ic, OTAU, p)
            for j in range(p):
                th[j] -= dtg[j] * tau[j]
        else:  # cached dt Gamma Y^T(qd, ...) (7.36)
            og = 3 * n + n * (p + 1) + 1
            YG = tr[og : og + p * n].reshape((p, n))
            for j in range(p):
                s = 0.0
                for i in range(n):
                    s += YG[j, i] * sig[i]
                th[j] -= s
        if adapt == 1:  # discrete (7.28): clip onto the box
            lo = _v(ws, ic, OLO, p)
            up = _v(ws, ic, OUP, p)
            for j in range(p):
                v = th[j]
                if v < lo[j]:
                    v = lo[j]
                if v > up[j]:
                    v = up[j]
                th[j] = v
    if ga != 0:  # forward Euler of (7.55)/(7.66)
        dt = ws[sc + S_DT]
        K0 = _v(ws, ic, OK0, n)
        rk = _v(ws, ic, ORATEK, n)
        lk = _v(ws, ic, OLEAKK, n)
        ts = tmp[:n]
        if ga == 1:
            for i in range(n):
                ts[i] = sig[i]
        else:
            _matvec(_v(ws, ic, OT, n * n).reshape((n, n)), sig, ts)
        for i in range(n):
            K = gx[i]
            gx[i] = K + (dt * rk[i]) * (ts[i] * ts[i] - lk[i] * (K - K0[i]))
        s2 = 0.0
        for i in range(n):
            s2 += sig[i] * sig[i]
        g5h = gx[n]
        leak = ws[sc + S_LG5] * (g5h - ws[sc + S_G50])
        gx[n] = g5h + dt * ws[sc + S_RG5] * (xs2 * s2 - leak)
        if ic[ADAPT_FC]:
            f0c = _v(ws, ic, OFC0, n)
            rf = _v(ws, ic, ORATEFC, n)
            lf = _v(ws, ic, OLEAKFC, n)
            for i in range(n):
                f = gx[n + 1 + i]
                gx[n + 1 + i] = f + (dt * rf[i]) * (-lf[i] * (f - f0c[i]) - sig[i])
    ws[sc + S_HS] = h_s
    return 0


@njit(cache=True, nogil=True, fastmath=_FM)
def _ic(ws):
    """The int64 header of ws (sizes, switches, offsets), stored bit for bit in its first slots."""
    return ws[:N_IC].view(np.int64)


@njit(cache=True, nogil=True, fastmath=_FM)
def prologue(ws, q, dq, tr):
    """First half of an ``"actual"``-compensation step: w, y = H w, q̇r, q̈r and the polarization.

    Returns 0, or 1 for a non-finite q or q̇.
    """
    return _prologue_impl(ws, _ic(ws), q, dq, tr)


@njit(cache=True, nogil=True, fastmath=_FM)
def finish_fused(ws, dq, Ya, Yb, u):
    """Second half of an ``"actual"`` step from the two Pinocchio regressors of the polarization.

    Fills ``u``; returns 0, or 2 for a non-finite torque.
    """
    ic = _ic(ws)
    Y = _fused_regressor(ws, ic, dq, Ya, Yb)
    if ic[REGMODE] == REG_IDENTITY:
        h_th = _actual_model(ws, ic, Ya, Yb, True, u)
    else:
        h_th = _actual_model(ws, ic, Y, Y, False, u)
    return _rest(ws, ic, dq, ws, h_th, u)


@njit(cache=True, nogil=True, fastmath=_FM)
def finish_generic(ws, dq, f0, Y, u):
    """Second half of an ``"actual"`` step given any regressor's ``(f0, Y)``; fills ``u``."""
    ic = _ic(ws)
    ft = _v(ws, ic, OTMP, ic[N])
    for i in range(ic[N]):
        ft[i] = f0[i]
    h_th = _actual_model(ws, ic, Y, Y, False, u)
    return _rest(ws, ic, dq, ws, h_th, u)


@njit(cache=True, nogil=True, fastmath=_FM)
def step(ws, q, dq, tr, u):
    """A whole ``"none"`` / ``"desired"``-compensation step; fills ``u``. Returns 0, 1 or 2."""
    ic = _ic(ws)
    st = _prologue_impl(ws, ic, q, dq, tr)
    if st != 0:
        return st
    h_th = 0.0
    if ic[COMP] == 2:
        h_th = _desired_model(ws, ic, tr, u)
    else:
        y = _v(ws, ic, OY, 2 * ic[N])
        n = ic[N]
        for i in range(n):
            u[i] = -y[n + i]
    return _rest(ws, ic, dq, tr, h_th, u)


@njit("void(float64[::1], float64[::1], float64[::1], float64[::1])", cache=True, nogil=True)
def polarize(dq, dqr, u, w):
    r"""The polarization of :func:`arc_pin.dynamics.slotine_li_regressor` in one call.

    :math:`u = (\dot q + \dot q_r)/2`, :math:`w = u - \dot q_r`, with the same two roundings as
    the NumPy expression.
    """
    for i in range(dq.shape[0]):
        a = (dq[i] + dqr[i]) * 0.5
        u[i] = a
        w[i] = a - dqr[i]


def compiled(dispatcher, *args):
    """Compile (or load from cache) ``dispatcher`` for the types of ``args``, run it once, return the entry.

    The compiled entry point skips the dispatcher's type resolution (≈ 0.15 µs a call); callers
    pass arguments of exactly these types (C-contiguous float64 arrays, the int64 ``ic``).
    Falls back to the dispatcher itself if numba's internals differ.
    """
    from numba import typeof

    dispatcher(*args)
    try:
        return dispatcher.overloads[tuple(typeof(a) for a in args)].entry_point
    except (AttributeError, KeyError, TypeError):
        return dispatcher


def robust_kind(rb) -> int | None:
    """The kernel code of a robust term of :mod:`arc_pin.control.robust` (exact class), else ``None``."""
    from arc_pin.control.robust import BoundaryLayer, ModifiedBoundaryLayer, NoRobust, TanhRobust

    return {
        NoRobust: ROB_NONE,
        ModifiedBoundaryLayer: ROB_MODIFIED,
        BoundaryLayer: ROB_BL,
        TanhRobust: ROB_TANH,
    }.get(type(rb))


def build(ctrl, fused=None) -> tuple[np.ndarray, np.ndarray]:
    """The ``ws`` and ``ic`` arrays of a configured :class:`ARCController`.

    Args:
        ctrl: the controller (after its own ``__init__`` checks and fused forms).
        fused: ``None`` (generic regressor call) or a dict with ``mode`` (``REG_IDENTITY`` or
            ``REG_PRODUCT``), ``nk`` (columns of Y_SL), ``phi0`` (nk,), ``arm``, ``visc``, ``coul``
            ((n,) or None), ``rr`` (the rows of P used, an index array) and ``P_rr`` for the product
            mode.

    Returns:
        ``(ws, ic)``; the layout is the one the kernels read (offsets in ``ic``).
    """
    n, nc, p = ctrl.nv, ctrl.compensator.nc, ctrl.p
    m = 2 * n + nc
    H = ctrl._H
    ic = np.zeros(N_IC, dtype=np.int64)
    chunks: list[np.ndarray] = [np.zeros(N_IC)]  # the int64 header (filled at the end)
    size = [N_IC]

    def put(slot, arr):
        a = np.ascontiguousarray(np.asarray(arr, dtype=float).reshape(-1))
        ic[slot] = size[0]
        chunks.append(a)
        size[0] += a.size

    ic[N], ic[NC], ic[P], ic[M], ic[NH] = n, nc, p, m, H.shape[0]
    ic[COMP] = COMP_CODES[ctrl.compensation]
    ic[ADAPT] = ADAPT_CODES[ctrl.adaptation]
    put(OH, H)
    put(OABD, ctrl._ABd if nc else np.zeros(0))
    put(OLO, ctrl.lower)
    put(OUP, ctrl.upper)
    put(ODTG, ctrl._dtGamma)
    put(OTHM, ctrl.theta_M)
    put(OSEPS, ctrl.eps_theta)
    sc = np.zeros(N_SC)
    sc[S_HF], sc[S_G5], sc[S_DT] = ctrl.h_f, ctrl.gamma5, ctrl.control_dt
    rb = ctrl.robust
    ks = np.zeros(0)
    eps = np.zeros(0)
    if ctrl._has_robust:
        kind = robust_kind(rb)
        if kind is None:
            raise TypeError(f"no compiled kernel for the robust term {type(rb).__name__}")
        ic[ROB] = kind
        if kind == ROB_MODIFIED:
            ks = rb.Ks
            sc[S_DELTA], sc[S_EPS1], sc[S_EPS2] = rb.delta, rb.eps1, rb.eps2
        elif kind == ROB_BL:
            sc[S_DELTA], sc[S_BETA1] = rb.delta, rb.beta1
        else:
            eps = np.broadcast_to(rb.eps, (n,))
    ic[HAS_ROBUST] = int(ctrl._has_robust)
    put(OKS, ks)
    put(OEPS, eps)
    lim = ctrl.torque_limit
    ic[HAS_LIM] = lim is not None
    put(OLIM, lim if lim is not None else np.zeros(0))
    ic[HAS_FC] = ctrl._fc is not None
    put(OFC, ctrl._fc if ctrl._fc is not None else np.zeros(0))
    ga = ctrl.gain_adaptation
    z = np.zeros(0)
    if ga is not None:
        ic[GA] = 1 if ga.T is None else 2
        ic[ADAPT_FC] = int(ga.adapt_fc)
        put(OT, ga.T if ga.T is not None else z)
        put(OK0, ga.K0)
        put(ORATEK, ga.rate_K)
        put(OLEAKK, ga.leak_K)
        put(OFC0, ga.fc0 if ga.adapt_fc else z)
        put(ORATEFC, ga.rate_fc if ga.adapt_fc else z)
        put(OLEAKFC, ga.leak_fc if ga.adapt_fc else z)
        sc[S_RG5], sc[S_LG5], sc[S_G50] = ga.rate_gamma5, ga.leak_gamma5, ga.gamma5_0
    else:
        for slot in (OT, OK0, ORATEK, OLEAKK, OFC0, ORATEFC, OLEAKFC):
            put(slot, z)
    ic[CHECK_OUT] = int(ctrl._check_out)
    if fused is not None:
        ic[REGMODE] = fused["mode"]
        phi0 = fused["phi0"]
        ic[HAS_PHI0] = phi0 is not None
        put(OPHI0, phi0 if phi0 is not None else z)
        for flag, slot, key in ((HAS_ARM, OARM, "arm"), (HAS_VISC, OVISC, "visc"), (HAS_COUL, OCOUL, "coul")):
            v = fused[key]
            ic[flag] = v is not None
            put(slot, v if v is not None else z)
        if fused["mode"] == REG_PRODUCT:
            rr = np.asarray(fused["rr"], dtype=float)
            put(RR0, rr)  # offset of the row indices (exact as floats)
            ic[RR1] = rr.size
            put(OPRR, fused["P_rr"])
        else:
            put(OPRR, z)
    else:
        for slot in (OPHI0, OARM, OVISC, OCOUL, OPRR):
            put(slot, z)
    put(OSC, sc)
    # states and scratch
    put(OW, np.zeros(m))
    th = np.zeros(p + 1)
    th[-1] = 1.0
    put(OTH, th)
    put(OY, np.zeros(H.shape[0]))
    for slot in (ODQR, ODDQR, OUH, OWH, OTMP, OTMP2):
        put(slot, np.zeros(max(n, nc)))
    put(OHH, np.zeros(n))
    put(OYB, np.zeros(n * p if fused is not None else 0))
    put(OTHP, np.zeros(p))
    put(OTAU, np.zeros(p))
    put(OGX, ga._x if ga is not None else np.zeros(1))  # the gain law's state (rebound to ws)
    ws = np.concatenate(chunks)
    ws[:N_IC] = ic.view(np.float64)
    return ws, ws[:N_IC].view(np.int64)
