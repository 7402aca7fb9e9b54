r"""Chapter 3: backstepping ARC of SISO nonlinear systems in semi-strict feedback form.

The plant class (3.1)-(3.2), of any relative degree :math:`n`:

.. math::
    \dot x_i = x_{i+1} + \theta^T\varphi_i(\bar x_i, t) + \Delta_i(x, t),\ 1 \le i < n, \qquad
    \dot x_n = \beta(x)u + \theta^T\varphi_n(x, t) + \Delta_n(x, t), \qquad y = x_1,

with :math:`\theta \in \Omega_\theta = \{\theta_{min} < \theta < \theta_{max}\}` and
:math:`|\Delta_i| \le \delta_i(\bar x_i, t)` ("semi-strict": the *bound* only depends on
:math:`\bar x_i = [x_1..x_i]`).

The law is built symbolically (SymPy) from the user's :math:`\varphi_i`, :math:`\beta`,
:math:`\delta_i` and lambdified to plain floating-point code once. The library differentiates the
virtual controls; nothing is hand-derived per example. The design is the tuning-function
backstepping of (3.7)-(3.37) written in the original coordinates (reading U4 of docs/readings.md, which
avoids the sign ambiguity of the printed p-terms; for :math:`n = 2` it is (3.8), (3.17), (3.23) exactly):

.. math::
    z_1 &= x_1 - x_{1d},\quad z_i = x_i - \alpha_{i-1}(\bar x_{i-1}, \hat\theta, t), \\
    \omega_i &= \varphi_i - \sum_{k<i}\frac{\partial\alpha_{i-1}}{\partial x_k}\varphi_k,\qquad
    \tau_i = \sum_{k\le i} w_k z_k\omega_k \quad (3.12),(3.22), \\
    h_i &= \theta_M^T|\omega_i| + \delta_i
      + \sum_{k<i}\Big|\frac{\partial\alpha_{i-1}}{\partial x_k}\Big|\delta_k
    \quad (3.10),(3.19),(3.33), \\
    \alpha_i &= -\frac{w_{i-1}}{w_i}z_{i-1} - k_i z_i - h_i\tanh\frac{\kappa h_i z_i}{\varepsilon_i}
      - \hat\theta_\pi^T\omega_i + \sum_{k<i}\frac{\partial\alpha_{i-1}}{\partial x_k}x_{k+1}
      + \frac{\partial\alpha_{i-1}}{\partial t} + \frac{\partial\alpha_{i-1}}{\partial\hat\theta}\Gamma\tau_i
      + \Big(\sum_{k=2}^{i-1} w_k z_k\frac{\partial\alpha_{k-1}}{\partial\hat\theta}\Big)\Gamma\omega_i, \\
    u &= \alpha_n/\beta(x)\ (3.36), \qquad \dot{\hat\theta} = \Gamma\tau_n\ (3.37),

with :math:`\hat\theta_\pi = \pi(\hat\theta)` the smooth projection (3.54) and :math:`\theta_M =
\theta_{max} - \theta_{min} + \varepsilon_\theta`. Here :math:`\partial/\partial t` is the total
derivative through the explicit time *and* the reference-filter states
:math:`x_{1d}, \dot x_{1d}, \ldots` (3.43), and :math:`\partial/\partial\hat\theta` includes the chain
rule through :math:`\pi` (factors :math:`\pi'`, :math:`\pi''`). With
:math:`V = \sum_i \tfrac12 w_i z_i^2 + V_\theta` (3.5) this gives
:math:`\dot V = -\sum_i w_i z_i[k_i z_i + h_i\tanh(\kappa h_i z_i/\varepsilon_i) - \tilde\Delta_i]`, so
:math:`\dot V \le -\sum w_i k_i z_i^2` when :math:`\Delta \equiv 0` (3.42).

Absolute values in :math:`h_i`, :math:`i < n`, are replaced by the smooth :math:`A_s(v) = \sqrt{v^2 + r}`
(3.11) so that :math:`h_i` can be differentiated; a factor SymPy proves non-negative (e.g.
:math:`x_1^2`) is used as it is, so :math:`h_1 = 4x_1^2 + 2` of §3.5 comes out exactly.

Controllers: ``"ARC"``; ``"DRC"`` (the same law with adaptation off, :math:`\Gamma = 0`, so every
:math:`\partial\alpha/\partial\hat\theta` term vanishes); ``"AC"`` (:math:`h_i = 0`, :math:`\pi` the
identity: the tuning-function adaptive law of Krstić et al. [62]).

Relative degree: the law needs :math:`\pi^{(n-1)}`; the smooth projection (3.54) of
:mod:`arc_pin.control.projection` provides :math:`\pi'` and :math:`\pi''`, so ARC supports
:math:`n \le 3` (AC and DRC any :math:`n`); a larger :math:`n` raises
:class:`~arc_pin.errors.SystemDefinitionError`.

Modules: :mod:`~arc_pin.theory.backstepping.system` (the plant class),
:mod:`~arc_pin.theory.backstepping.design` (the symbolic recursion above),
:mod:`~arc_pin.theory.backstepping.controller` (the sampled-data controller: law, adaptation, filter),
:mod:`~arc_pin.theory.backstepping.examples` (§3.5 and an :math:`n = 3` system).
"""

from arc_pin.theory.backstepping.controller import MODES, BacksteppingController
from arc_pin.theory.backstepping.examples import (
    section_3_5_disturbance,
    section_3_5_system,
    third_order_example,
)
from arc_pin.theory.backstepping.system import SemiStrictFeedbackSystem

__all__ = [
    "MODES",
    "BacksteppingController",
    "SemiStrictFeedbackSystem",
    "section_3_5_disturbance",
    "section_3_5_system",
    "third_order_example",
]
