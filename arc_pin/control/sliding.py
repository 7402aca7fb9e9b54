r"""Dynamic sliding mode: the compensator :math:`(A_z, B_z, C_z, D_z)` of (7.5)–(7.12).

Every chapter-7 law tracks :math:`q_d(t)` by keeping the *sliding variable* :math:`\sigma` small.
With the compensator (7.5)

.. math::
    \dot z = A_z z + B_z e, \qquad y_z = C_z z + D_z e, \qquad e = q - q_d,

the sliding variable and the reference velocity are (7.6)

.. math::
    \sigma = \dot e + y_z = \dot q - \dot q_r, \qquad \dot q_r = \dot q_d - y_z, \qquad
    \ddot q_r = \ddot q_d - C_z (A_z z + B_z e) - D_z \dot e .

On :math:`\sigma = 0` the error obeys :math:`e = G_\sigma^{-1}(s)\sigma` (7.7) with
:math:`G_\sigma(s) = sI + C_z(sI - A_z)^{-1}B_z + D_z` (7.8). In state space (7.9)–(7.10),
:math:`x_\sigma = [z; e]`,

.. math::
    \dot x_\sigma = A_\sigma x_\sigma + B_\sigma \sigma, \quad
    A_\sigma = \begin{bmatrix} A_z & B_z \\ -C_z & -D_z \end{bmatrix}, \quad
    B_\sigma = \begin{bmatrix} 0 \\ I_n \end{bmatrix}, \quad C_\sigma = [0,\ I_n],

and for any s.p.d. :math:`Q_\sigma` the Lyapunov equation (7.11)
:math:`A_\sigma^T P_\sigma + P_\sigma A_\sigma = -Q_\sigma` has an s.p.d. solution, which gives the
feedback gain :math:`K_x = B_\sigma^T P_\sigma` of (7.34), (7.48), (7.53), (7.65).

The initial compensator state solves (7.12) :math:`C_z z(0) = -\dot e(0) - D_z e(0)` (least squares
when :math:`C_z` is not square, exact when it has full row rank), so that :math:`\sigma(0) = 0` and the
reaching phase disappears. Without compensator (:math:`n_c = 0`, the "(NI)" controllers, SLAC, DCAL)
the sliding variable is the plain :math:`\sigma = \dot e + D_z e` and :math:`x_\sigma = e`.

Remark 21's integrator :math:`G_\sigma^{-1}(s) = s/(s^2 + k_p s + k_i)\,I_n` is built by
:meth:`DynamicCompensator.integrator`. The dissertation writes it with :math:`C_z = I, B_z = k_i I`;
this module's default realization is :math:`B_z = I, C_z = k_i I`, i.e. :math:`z = \int e\,dt`
[rad·s]. Both have the same :math:`G_\sigma` (hence the same :math:`\sigma`, :math:`\dot q_r`,
:math:`\ddot q_r`); only the scaling of :math:`z` inside :math:`x_\sigma` differs, which matters for
:math:`K_x` and :math:`\lVert x_\sigma\rVert`. The :math:`K_x` printed in §7.4.2 is the Lyapunov gain of
the :math:`z = \int e` realization (to 4 %), not of the printed one (see ``docs/notes/chapter-7.md``).

In sampled data the compensator is advanced with the exact zero-order-hold discretization
:math:`z_{k+1} = e^{A_z\Delta T} z_k + \int_0^{\Delta T} e^{A_z s}ds\,B_z e_k` (for the integrator,
:math:`z_{k+1} = z_k + \Delta T\, B_z e_k`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from arc_pin._jit import dot, jit, matvec
from arc_pin.errors import GainError, NonFiniteError, ShapeError

__all__ = ["DynamicCompensator", "solve_lyapunov", "sliding_errors", "sliding_signals", "zoh_advance"]


# --- the per-step arithmetic, once (compiled by numba when installed) -----------------------------
@jit
def sliding_errors(w, q, dq, qd, dqd):
    r"""Write :math:`\dot e = \dot q - \dot q_d` and :math:`e = q - q_d` into :math:`w = [\dot e; z; e]`.

    :math:`z` (the middle block) is left as it is. Returns
    :math:`(\lVert x_\sigma\rVert^2, \lVert\dot e\rVert^2)` with :math:`x_\sigma = [z; e]` (7.9).
    """
    n = q.shape[0]
    m = w.shape[0]
    np.subtract(dq, dqd, w[:n])
    np.subtract(q, qd, w[m - n :])
    x = w[n:]
    de = w[:n]
    return dot(x, x), dot(de, de)


@jit
def sliding_signals(S, w, out):
    r"""``out`` = the linear signals :math:`S w` of the dynamic sliding mode (rows of ``signal_rows``)."""
    return matvec(S, w, out)


@jit
def zoh_advance(w, ABd):
    r""":math:`z_{k+1} = A_d z_k + B_d e_k = [A_d | B_d]\,x_\sigma`, in place in :math:`w` (7.5)."""
    nc = ABd.shape[0]
    if nc:
        n = (w.shape[0] - nc) // 2
        w[n : n + nc] = matvec(ABd, w[n:], np.empty(nc))  # z+ overwrites z: a temporary


def _matrix(name: str, value, shape: tuple[int, int]) -> np.ndarray:
    """A finite float matrix of ``shape``; a vector of length ``shape[0]`` means a diagonal."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0 and shape[0] == shape[1]:
        a = float(a) * np.eye(shape[0])
    elif a.ndim == 1 and shape[0] == shape[1] and a.shape[0] == shape[0]:
        a = np.diag(a)
    if a.shape != shape:
        raise ShapeError(
            f"{name} must have shape {shape} (or be a scalar/diagonal of length {shape[0]} "
            f"when square); got {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} must be finite; got {a}")
    return a


def solve_lyapunov(A_sigma: np.ndarray, Q_sigma: np.ndarray) -> np.ndarray:
    r"""The s.p.d. :math:`P_\sigma` of (7.11), :math:`A_\sigma^T P_\sigma + P_\sigma A_\sigma = -Q_\sigma`.

    Args:
        A_sigma: Hurwitz matrix, shape (m, m).
        Q_sigma: symmetric positive definite, shape (m, m) (a vector means a diagonal).

    Raises:
        GainError: if :math:`Q_\sigma` is not s.p.d. or :math:`A_\sigma` is not Hurwitz (then no
            s.p.d. solution exists).
    """
    A = np.asarray(A_sigma, dtype=float)
    m = A.shape[0]
    Q = _matrix("Q_sigma", Q_sigma, (m, m))
    if not np.allclose(Q, Q.T) or np.linalg.eigvalsh(0.5 * (Q + Q.T)).min() <= 0:
        raise GainError(
            f"Q_sigma must be symmetric positive definite; eigenvalues "
            f"{np.linalg.eigvalsh(0.5 * (Q + Q.T)).tolist()}"
        )
    ev = np.linalg.eigvals(A)
    if np.any(ev.real >= 0):
        raise GainError(
            f"A_sigma must be Hurwitz for (7.11) to have an s.p.d. solution; eigenvalues "
            f"{ev.tolist()} (are D_z and the compensator gains positive?)"
        )
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
    return 0.5 * (P + P.T)


class DynamicCompensator:
    r"""The compensator (7.5) and the sliding variable (7.6) of the dynamic sliding mode.

    Args:
        nv: number of joints :math:`n`.
        Dz: :math:`D_z`, shape (n, n), a diagonal (n,) or a scalar [1/s]; must make
            :math:`A_\sigma` Hurwitz.
        Az: :math:`A_z`, shape (nc, nc) [1/s]; ``None`` for no compensator (:math:`n_c = 0`).
        Bz: :math:`B_z`, shape (nc, n).
        Cz: :math:`C_z`, shape (n, nc).

    Attributes:
        nc: compensator order :math:`n_c` (0 when off).
        A_sigma, B_sigma, C_sigma: (7.10).
    """

    def __init__(self, nv: int, Dz, Az=None, Bz=None, Cz=None):
        self.nv = n = int(nv)
        self.Dz = _matrix("Dz", Dz, (n, n))
        if Az is None and Bz is None and Cz is None:
            nc = 0
        else:
            if Az is None or Bz is None or Cz is None:
                raise GainError("Az, Bz and Cz must be given together (or none of them for no compensator)")
            Az_a = np.asarray(Az, dtype=float)
            nc = int(Az_a.shape[0]) if Az_a.ndim == 2 else n
        self.nc = nc
        self.Az = _matrix("Az", Az, (nc, nc)) if nc else np.zeros((0, 0))
        self.Bz = _matrix("Bz", Bz, (nc, n)) if nc else np.zeros((0, n))
        self.Cz = _matrix("Cz", Cz, (n, nc)) if nc else np.zeros((n, 0))
        self.A_sigma = np.block([[self.Az, self.Bz], [-self.Cz, -self.Dz]])
        self.B_sigma = np.vstack([np.zeros((nc, n)), np.eye(n)])
        self.C_sigma = np.hstack([np.zeros((n, nc)), np.eye(n)])
        ev = np.linalg.eigvals(self.A_sigma)
        if np.any(ev.real >= 0):
            raise GainError(
                f"the dynamic sliding mode G_sigma^-1(s) must be stable: A_sigma has eigenvalues "
                f"{np.round(ev, 6).tolist()} with non-negative real part (7.9)-(7.10)"
            )
        mats = (self.Dz,) if nc == 0 else (self.Az, self.Bz, self.Cz, self.Dz)
        #: True when every matrix is square diagonal (the fused element-wise path of the controller)
        self._diag = nc in (0, n) and all(np.count_nonzero(m - np.diag(np.diag(m))) == 0 for m in mats)
        self._dt = None

    # --- constructors ------------------------------------------------------------------------------
    @classmethod
    def integrator(cls, nv: int, kp, ki, realization: str = "z_int_e") -> DynamicCompensator:
        r"""Remark 21's integrator, :math:`G_\sigma^{-1}(s) = s/(s^2 + k_p s + k_i)`.

        Args:
            nv: number of joints.
            kp: :math:`k_p > 0` [1/s], scalar or per joint (:math:`D_z = k_p I`).
            ki: :math:`k_i > 0` [1/s²], scalar or per joint.
            realization: ``"z_int_e"`` (default, :math:`A_z = 0, B_z = I, C_z = k_i I`, so
                :math:`z = \int e`) or ``"dissertation"`` (:math:`A_z = 0, B_z = k_i I, C_z = I`).
        """
        kp_v = np.broadcast_to(np.asarray(kp, dtype=float), (nv,))
        ki_v = np.broadcast_to(np.asarray(ki, dtype=float), (nv,))
        if np.any(kp_v <= 0) or np.any(ki_v <= 0):
            raise GainError(f"integrator gains kp, ki must be > 0; got kp={kp_v}, ki={ki_v}")
        if realization == "z_int_e":
            return cls(nv, np.diag(kp_v), Az=np.zeros((nv, nv)), Bz=np.eye(nv), Cz=np.diag(ki_v))
        if realization == "dissertation":
            return cls(nv, np.diag(kp_v), Az=np.zeros((nv, nv)), Bz=np.diag(ki_v), Cz=np.eye(nv))
        raise GainError(f"realization must be 'z_int_e' or 'dissertation'; got {realization!r}")

    @classmethod
    def plain(cls, nv: int, Dz) -> DynamicCompensator:
        r"""No compensator: :math:`\sigma = \dot e + D_z e`, :math:`x_\sigma = e` ("(NI)", SLAC, DCAL)."""
        return cls(nv, Dz)

    # --- design ------------------------------------------------------------------------------------
    def lyapunov(self, Q_sigma) -> np.ndarray:
        r""":math:`P_\sigma` of (7.11) for this :math:`A_\sigma`."""
        return solve_lyapunov(self.A_sigma, Q_sigma)

    def kx_from_lyapunov(self, Q_sigma) -> np.ndarray:
        r""":math:`K_x = B_\sigma^T P_\sigma`, shape (n, n_c + n) (7.34)."""
        return self.B_sigma.T @ self.lyapunov(Q_sigma)

    def initial_state(self, e0, de0) -> np.ndarray:
        r""":math:`z(0)` solving (7.12) :math:`C_z z(0) = -\dot e(0) - D_z e(0)` (least squares).

        When :math:`C_z` has full row rank the solution is exact and :math:`\sigma(0) = 0`.
        """
        if self.nc == 0:
            return np.zeros(0)
        rhs = -np.asarray(de0, dtype=float) - self.Dz @ np.asarray(e0, dtype=float)
        return np.linalg.lstsq(self.Cz, rhs, rcond=None)[0]

    def discretize(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        r"""Zero-order-hold matrices :math:`(A_d, B_d)`, :math:`z_{k+1} = A_d z_k + B_d e_k`."""
        nc, n = self.nc, self.nv
        if nc == 0:
            return np.zeros((0, 0)), np.zeros((0, n))
        big = np.zeros((nc + n, nc + n))
        big[:nc, :nc] = self.Az
        big[:nc, nc:] = self.Bz
        E = scipy.linalg.expm(big * dt)
        return E[:nc, :nc].copy(), E[:nc, nc:].copy()

    # --- evaluation: the rows the controller's law uses, y = S w with w = [e'; z; e] ------------------
    def signal_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""The (n, 2n + n_c) rows of :math:`\sigma, y_z, \dot y_z` in :math:`w = [\dot e; z; e]`.

        :math:`\sigma = [I | C_z | D_z]w`, :math:`y_z = C_z z + D_z e = [0 | C_z | D_z]w` and
        :math:`\dot y_z = C_z(A_z z + B_z e) + D_z\dot e = [D_z | C_zA_z | C_zB_z]w`, so that (7.6)
        :math:`\dot q_r = \dot q_d - y_z` and :math:`\ddot q_r = \ddot q_d - \dot y_z`.
        """
        n = self.nv
        S = np.hstack([np.eye(n), self.Cz, self.Dz])
        Yz = np.hstack([np.zeros((n, n)), self.Cz, self.Dz])
        dYz = np.hstack([self.Dz, self.Cz @ self.Az, self.Cz @ self.Bz])
        return S, Yz, dYz

    def reference(self, z, e, de, dqd, ddqd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""(:math:`\sigma`, :math:`\dot q_r`, :math:`\ddot q_r`) of (7.6) at one instant."""
        w = np.concatenate([np.asarray(de, float), np.asarray(z, float).reshape(-1), np.asarray(e, float)])
        S = np.ascontiguousarray(np.vstack(self.signal_rows()))
        y = sliding_signals(S, w, np.empty(S.shape[0]))
        n = self.nv
        return y[:n], np.asarray(dqd, float) - y[n : 2 * n], np.asarray(ddqd, float) - y[2 * n :]

    def z_dot(self, z, e) -> np.ndarray:
        r""":math:`\dot z = A_z z + B_z e` (7.5)."""
        if self.nc == 0:
            return np.zeros(0)
        return self.Az @ z + self.Bz @ e
