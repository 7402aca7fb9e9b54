r"""The force layer of §8.3's backstepping design and its Lyapunov function, (8.108)–(8.125).

:func:`force_layer` is the virtual control :math:`u_f` (8.116) of the first step with the partial
derivatives the second step needs ((8.127)–(8.128)); :func:`lyapunov_V` is (8.125). The law that
uses them is :class:`~arc_pin.constrained.stiffness.StiffnessARC`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["force_layer", "lyapunov_V"]


def force_layer(
    eta: float,
    sigma_f: float,
    theta_f_pi: float,
    dpi: float,
    *,
    D2: float,
    theta_fM: float,
    eps_f: float,
    delta_f: float = 0.0,
) -> dict:
    r"""The virtual control :math:`u_f` (8.116) and its partial derivatives (scalar case).

    .. math::
        u_f = \hat\theta_{f\pi}\eta - D_2\sigma_f
              - \frac{\theta_{fM}^2\eta^2 + \delta_f^2}{4\varepsilon_f}\sigma_f .

    Args:
        eta: :math:`\eta = \dot f_{nd} - D_1e_f` [N/s] (8.111).
        sigma_f: :math:`\sigma_f` [N] (8.109).
        theta_f_pi: :math:`\pi(\hat\theta_f)` [m/N].
        dpi: :math:`\pi'(\hat\theta_f)`.
        D2: :math:`D_2 > 0` [m/(N·s)].
        theta_fM: :math:`\theta_{fM}` [m/N], bound of :math:`|\tilde\theta_{f\pi}|`.
        eps_f: :math:`\varepsilon_f > 0` [N·m/s], accuracy of (7.18).
        delta_f: :math:`\delta_f \ge |\dot r_{fe}|` [m/s] (8.115).

    Returns:
        dict with ``u_f`` [m/s], ``u_fs`` [m/s], ``h_f`` [m/s], ``du_deta``, ``du_dsigma``,
        ``du_dtheta`` (:math:`\partial u_f/\partial\hat\theta_f`).
    """
    h2 = theta_fM**2 * eta**2 + delta_f**2
    ks = h2 / (4.0 * eps_f)
    u_fs = -ks * sigma_f
    return {
        "u_f": theta_f_pi * eta - D2 * sigma_f + u_fs,
        "u_fs": u_fs,
        "h_f": math.sqrt(h2),
        "du_deta": theta_f_pi - theta_fM**2 * eta * sigma_f / (2.0 * eps_f),
        "du_dsigma": -D2 - ks,
        "du_dtheta": dpi * eta,
    }


def lyapunov_V(sigma_f, x_sigma_p, z2, *, K_f: float, w_f: float, P_sigma_p, M_r) -> float:
    r"""The Lyapunov function (8.125) (without parameter-error terms).

    .. math::
        V = \tfrac12 w_f K_f\sigma_f^2 + \tfrac12 x_{\sigma p}^TP_{\sigma p}x_{\sigma p}
            + \tfrac12 z_2^TM_r z_2 .

    Args:
        sigma_f: :math:`\sigma_f` [N].
        x_sigma_p: :math:`[z_p; e_p]`.
        z2: :math:`z_2 = \dot r - u_{1d}` (n,) [m/s].
        K_f: the *true* compliance [m/N].
        w_f: weight :math:`w_f`.
        P_sigma_p: :math:`P_{\sigma p}` of (8.123).
        M_r: the *true* task-space inertia (n, n) [kg].
    """
    x = np.asarray(x_sigma_p, dtype=float)
    z = np.asarray(z2, dtype=float)
    return float(0.5 * w_f * K_f * float(sigma_f) ** 2 + 0.5 * x @ P_sigma_p @ x + 0.5 * z @ M_r @ z)
