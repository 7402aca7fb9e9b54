r"""Chapter 6: ARC of MIMO semi-strict feedback systems with input-channel uncertainty (§6.2, r = 2).

The class (6.3) with two layers (:math:`r = 2`), :math:`x_1 \in \mathbb R^{m_1}`,
:math:`x_2 \in \mathbb R^{m_2}`, :math:`m_1 \le m_2`:

.. math::
    \dot x_1 &= f_1(x_1,t) + F_1(x_1,t)\theta + B_1(x_1,\theta,t)\,U_2x_2 + D_1(x_1,t)\Delta_1, \\
    \dot x_2 &= f_2(x,t) + F_2(x,t)\theta + B_2(x,t)\,u + D_2(x,t)\Delta_2, \\
    y &= [x_1;\ N_2^Tx_2],

with :math:`U_2 = [I_{m_1}\ 0]` (the first :math:`m_1` states of :math:`x_2` drive layer 1),
:math:`N_2^T x_2` the remaining :math:`m_2 - m_1` outputs, :math:`B_1 = B_1^0 + \sum_j\theta_j B_{1j}`
affine in :math:`\theta` (the *input-channel uncertainty*, Assumption 14), :math:`B_2` known and
invertible (:math:`M = I`), :math:`\|\Delta_i\| \le \delta_i` (6.4). Notation:
:math:`G_1(v)\theta := B_1^1(\theta)v`, i.e. :math:`G_1(v) = [B_{11}v, \ldots, B_{1p}v]`, and
:math:`G_1^l(w) = [B_{11}^Tw, \ldots, B_{1p}^Tw]` so that :math:`w^TG_1(v) = v^TG_1^l(w)`.

Design (6.5)-(6.37) for :math:`r = 2`, with :math:`\hat\theta_\pi = \pi(\hat\theta)` (3.54),
:math:`\theta_M = \|\theta_{max} - \theta_{min} + \varepsilon_\theta\|` and
:math:`k_{zi} = 1/(4\varepsilon_{ei})` (U7 of docs/readings.md):

* Step 1 (6.7)-(6.10): :math:`z_1 = x_1 - y_{t1}`, :math:`L_1 = B_1(x_1, \hat\theta_\pi, t)`,

  .. math::
      \alpha_{1a} &= L_1^{-1}[\dot y_{t1} - f_1 - F_1\hat\theta_\pi - E_1^{-1}Q_1z_1], \qquad
      \alpha_{1s} = -\frac{k_{z1}}{1-\delta_{u1}}h_1^2L_1^{-1}E_1^{-1}z_1, \\
      h_1 &\ge \theta_M\|E_1[F_1 + G_1(\alpha_{1a})]\| + \|E_1D_1\|\delta_1, \qquad
      \delta_{u1} \ge \sup_\theta\|E_1B_1^1(\tilde\theta_\pi)L_1^{-1}E_1^{-1}\|, \\
      \tau_1 &= -(F_1 + G_1(\alpha_1))^TE_1z_1 .

  Here :math:`\delta_{u1} = \sum_j\theta_{jM}\|E_1B_{1j}L_1^{-1}E_1^{-1}\|` (a smooth upper bound)
  unless a constant is given; norms are smooth Frobenius norms :math:`\sqrt{\|\cdot\|_F^2 + r}` so that
  :math:`\alpha_1` can be differentiated.
* Step 2 (6.16)-(6.34): :math:`z_2 = x_2 - [\alpha_1; y_{t2}]`, with
  :math:`A_x = \partial\alpha_1/\partial x_1` and :math:`A_\theta = \partial\alpha_1/\partial\hat\theta`
  (SymPy, through :math:`\pi`),

  .. math::
      \varphi_2' &= F_2 - U_2^TA_x(F_1 + G_1(U_2x_2)) + E_2^{-1}U_2^TG_1^l(E_1z_1), \qquad
      \tau_2 = \tau_1 - \varphi_2'^TE_2z_2, \qquad \dot{\hat\theta} = -\Gamma\tau_2 \ (6.35), \\
      B_2u &= -f_2 - F_2\hat\theta_\pi + U_2^T\dot\alpha_{1,c} + N_2\dot y_{t2}
             - E_2^{-1}U_2^TL_1^TE_1z_1 - E_2^{-1}Q_2z_2 - k_{z2}h_2^2E_2^{-1}z_2, \\
      h_2 &\ge \theta_M\|E_2\varphi_2'\| + \|E_2U_2^TA_xD_1\|\delta_1 + \|E_2D_2\|\delta_2,

  where :math:`\dot\alpha_{1,c} = A_x(f_1 + B_1^0U_2x_2 + (F_1 + G_1(U_2x_2))\hat\theta_\pi) +
  A_\theta\dot{\hat\theta} + \partial\alpha_1/\partial y_{t1}\,\dot y_{t1} + \partial\alpha_1/\partial\dot
  y_{t1}\,\ddot y_{t1} + \partial\alpha_1/\partial t` is the computable part of :math:`\dot\alpha_1`. Since
  :math:`r = 2`, the actual :math:`\dot{\hat\theta}` is available when :math:`u` is computed, so no
  tuning-function correction is needed. With :math:`V = \tfrac12z_1^TE_1z_1 + \tfrac12z_2^TE_2z_2 +
  V_\theta` this gives :math:`\dot V \le -z_1^TQ_1z_1 - z_2^TQ_2z_2` when :math:`\Delta = 0`.
* Reference filters (6.5): block 1 of order 2 (:math:`\beta_{11}, \beta_{12}`), block 2 of order 1
  (:math:`\beta_{21}`), initialized by (6.11), (6.14) and (6.28) so that :math:`z(0) = 0`.

Controllers: ``"ARC"``, ``"DRC"`` (no adaptation), ``"AC"`` (:math:`h_i = 0`, :math:`\pi` the identity).

Modules: :mod:`~arc_pin.theory.mimo.system` (the plant class), :mod:`~arc_pin.theory.mimo.design`
(step 1 in SymPy), :mod:`~arc_pin.theory.mimo.controller` (step 2, the adaptation and the filters at
each sample), :mod:`~arc_pin.theory.mimo.examples` (§6.3).
"""

from arc_pin.theory.mimo.controller import MODES, MimoController
from arc_pin.theory.mimo.examples import section_6_3_disturbance, section_6_3_system
from arc_pin.theory.mimo.system import MimoSemiStrictSystem

__all__ = [
    "MODES",
    "MimoController",
    "MimoSemiStrictSystem",
    "section_6_3_disturbance",
    "section_6_3_system",
]
