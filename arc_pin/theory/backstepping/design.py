r"""The symbolic tuning-function backstepping design (3.7)-(3.37), in SymPy.

For a :class:`~arc_pin.theory.backstepping.system.SemiStrictFeedbackSystem`; no number is evaluated here.

Step :math:`i` of the recursion (:math:`z_i`, :math:`\omega_i`, :math:`\tau_i`, :math:`h_i`,
:math:`\alpha_i`, in the original coordinates) is written out in the docstring of
:mod:`arc_pin.theory.backstepping`; each method below cites its equations.

The symbols: :math:`\hat\theta_\pi` (``P``), the projection derivatives :math:`\pi^{(m)}(\hat\theta)`
(``D[m-1]``), the reference-filter states :math:`x_{1d}, \dot x_{1d}, \ldots, x_{1d}^{(n)}` (``R``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp

from arc_pin.control.robust import KAPPA
from arc_pin.theory.backstepping.system import SemiStrictFeedbackSystem


def _sabs(e: sp.Expr, r: float, exact: bool) -> sp.Expr:
    """|e| if SymPy knows its sign, else the smooth A_s(e) = sqrt(e^2 + r) (3.11) (or Abs if exact)."""
    if e == 0:
        return sp.Integer(0)
    if e.is_nonnegative:
        return e
    if e.is_nonpositive:
        return -e
    return sp.Abs(e) if exact or r == 0 else sp.sqrt(e**2 + r)


class BacksteppingDesign:
    r"""The virtual controls :math:`\alpha_1..\alpha_n` of (3.7)-(3.37) as SymPy expressions.

    Args:
        system: the plant class.
        mode: ``"ARC"``, ``"DRC"`` (:math:`\Gamma = 0` in the law) or ``"AC"`` (:math:`h_i = 0`).
        k: gains :math:`k_i`, shape (n,).
        w: weights :math:`w_i`, shape (n,).
        gamma: adaptation rates :math:`\Gamma = \mathrm{diag}(\gamma)`, shape (p,).
        theta_M: :math:`\theta_M = \theta_{max} - \theta_{min} + \varepsilon_\theta`, shape (p,).
        eps: accuracies :math:`\varepsilon_i` (SymPy expressions of the system's time symbol).
        smooth_abs_r: :math:`r` of :math:`A_s(v) = \sqrt{v^2 + r}` (3.11) in :math:`h_i`, :math:`i < n`.
        exact_abs_last: :math:`|\cdot|` in :math:`h_n` (3.55).

    After construction :attr:`symbols` holds ``x``, ``t``, ``P``, ``D``, ``R`` (the argument symbols) and
    ``z``, ``omega``, ``alpha``, ``h``, ``tau`` (:math:`\tau_n`), ``dalpha_dtheta`` (per step, through
    :math:`\pi`; zeros for the last step, which the law does not differentiate).
    """

    def __init__(
        self,
        system: SemiStrictFeedbackSystem,
        *,
        mode: str,
        k: np.ndarray,
        w: np.ndarray,
        gamma: np.ndarray,
        theta_M: np.ndarray,
        eps: list[sp.Expr],
        smooth_abs_r: float,
        exact_abs_last: bool,
    ):
        S, n, p = system, system.n, system.p
        self.system, self.n, self.p = S, n, p
        self.k, self.w, self.eps = k, w, eps
        self.smooth_abs_r, self.exact_abs_last = smooth_abs_r, exact_abs_last
        self.xs, self.ts = list(S.xs), S.ts
        self.P = list(sp.symbols(f"thp1:{p + 1}", real=True))  # theta_hat_pi
        self.nd = max(n - 1, 1)
        self.D = [list(sp.symbols(f"d{m}_1:{p + 1}", real=True)) for m in range(1, self.nd + 1)]  # pi^(m)
        self.R = list(sp.symbols(f"r0:{n + 1}", real=True))  # x1d, x1d', ..., x1d^(n)
        adapt = mode != "DRC"
        self.G = [sp.Float(g) if adapt else sp.Integer(0) for g in gamma]
        self.robust = mode != "AC"
        self.thM = [sp.Float(v) for v in theta_M]
        self.symbols = self._recursion()

    @property
    def args(self) -> list:
        """The argument lists of the lambdified law: ``[x, theta_hat_pi, pi-derivatives (flat), R, t]``."""
        return [self.xs, self.P, [s for row in self.D for s in row], self.R, self.ts]

    def d_theta(self, a: sp.Expr) -> list[sp.Expr]:
        r""":math:`\partial a/\partial\hat\theta` through :math:`\hat\theta_\pi = \pi(\hat\theta)`.

        The chain rule through the :math:`\pi`-derivative symbols (factors :math:`\pi'`, :math:`\pi''`).
        """
        P, D = self.P, self.D
        out = []
        for j in range(self.p):
            g = sp.diff(a, P[j]) * D[0][j]
            for m in range(self.nd - 1):
                g += sp.diff(a, D[m][j]) * D[m + 1][j]
            out.append(g)
        return out

    def d_time(self, a: sp.Expr) -> sp.Expr:
        """Known time derivative through t and the reference states (3.43)."""
        R = self.R
        return sp.diff(a, self.ts) + sum(sp.diff(a, R[m]) * R[m + 1] for m in range(self.n))

    def omega(self, i: int, dax: list[sp.Expr]) -> list[sp.Expr]:
        r""":math:`\omega_i = \varphi_i - \sum_{k<i}(\partial\alpha_{i-1}/\partial x_k)\varphi_k`.

        (3.12), (3.22); ``i`` is 0-based, ``dax[k]`` is :math:`\partial\alpha_{i-1}/\partial x_k`.
        """
        phi = self.system.phi
        return [phi[i][j] - sum(dax[k] * phi[k][j] for k in range(i)) for j in range(self.p)]

    def bound(self, i: int, om: list[sp.Expr], dax: list[sp.Expr]) -> sp.Expr:
        r"""The robust bound :math:`h_i` (3.10), (3.19), (3.33); 0 for AC.

        Smooth :math:`A_s` (3.11) for :math:`i < n`, :math:`|\cdot|` for :math:`h_n` with
        ``exact_abs_last`` (3.55).
        """
        if not self.robust:
            return sp.Integer(0)
        delta = self.system.delta
        exact = i == self.n - 1 and self.exact_abs_last
        r = self.smooth_abs_r
        return (
            sum(self.thM[j] * _sabs(om[j], r, exact) for j in range(self.p))
            + delta[i]
            + sum(_sabs(dax[k], r, exact) * delta[k] for k in range(i))
        )

    def _recursion(self) -> dict[str, Any]:
        """Steps 1..n of the design: z_i, omega_i, h_i, tau_i, alpha_i and d alpha_i / d theta_hat."""
        n, p, xs = self.n, self.p, self.xs
        z: list[sp.Expr] = []
        omega: list = []
        alphas: list[sp.Expr] = []
        dalpha_dth: list = []
        h_list: list[sp.Expr] = []
        tau = [sp.Integer(0)] * p
        alpha_prev = self.R[0]
        for i in range(n):
            zi = xs[i] - alpha_prev
            dax = [sp.diff(alpha_prev, xs[k]) for k in range(i)]
            om = self.omega(i, dax)
            hi = self.bound(i, om, dax)
            tau = [tau[j] + sp.Float(self.w[i]) * zi * om[j] for j in range(p)]
            ai = self._alpha(i, zi, om, hi, dax, alpha_prev, tau, z, dalpha_dth)
            z.append(zi)
            omega.append(om)
            h_list.append(hi)
            alphas.append(ai)
            dalpha_dth.append(self.d_theta(ai) if i < n - 1 else [sp.Integer(0)] * p)
            alpha_prev = ai
        return {
            "x": xs,
            "t": self.ts,
            "P": self.P,
            "D": self.D,
            "R": self.R,
            "z": z,
            "omega": omega,
            "alpha": alphas,
            "h": h_list,
            "tau": tau,
            "dalpha_dtheta": dalpha_dth,
        }

    def _alpha(self, i, zi, om, hi, dax, alpha_prev, tau, z, dalpha_dth) -> sp.Expr:
        r"""The virtual control :math:`\alpha_i` of the module text (0-based ``i``).

        (3.8) for step 1, (3.17) for step 2, (3.23)/(3.36) with the tuning-function terms for the later
        steps.
        """
        p, xs, P, G, w = self.p, self.xs, self.P, self.G, self.w
        ai = (
            -sp.Float(self.k[i]) * zi
            - hi * sp.tanh(KAPPA * hi * zi / self.eps[i])
            - sum(P[j] * om[j] for j in range(p))
            + sum(dax[k] * xs[k + 1] for k in range(i))
            + self.d_time(alpha_prev)
        )
        if i >= 1:
            ai += -sp.Float(w[i - 1] / w[i]) * z[i - 1]
            dth = dalpha_dth[i - 1]
            ai += sum(dth[j] * G[j] * tau[j] for j in range(p))
            # cross term (Σ_{k=2}^{i-1} w_k z_k ∂α_{k-1}/∂θ̂) Γ ω_i
            for kk in range(1, i):
                dk = dalpha_dth[kk - 1]
                ai += sp.Float(w[kk]) * z[kk] * sum(dk[j] * G[j] * om[j] for j in range(p))
        return ai
