r"""Uncertain-parameter spaces: θ with bounds Ωθ and an affine map to Pinocchio's parameters.

The full "physical" parameter vector of a model with :math:`n_b` moving bodies is

.. math::

    \phi = [\pi_1, \dots, \pi_{n_b}, J_a, F_v, F_c] \in \mathbb{R}^{10 n_b + 3 n_v}

(Pinocchio's 10 dynamic parameters per body, armature, viscous and Coulomb friction; see
:func:`arc_pin.dynamics.dynamic_parameters`). An uncertain parameter vector θ enters affinely,
:math:`\phi = \phi_0 + P\theta`, so that with the full regressor :math:`W` of
:func:`arc_pin.dynamics.full_regressor`

.. math::

    f_0 + Y\theta = W\phi_0 + W P\theta
        = M(q)\ddot q_r + C(q, \dot q)\dot q_r + G(q) + J_a\ddot q_r + F_v\dot q_r
          + F_c\,\mathrm{sign}(\dot q_r),

the linear parametrization (7.2) of Yao (1996) (:math:`f_0 = W\phi_0`, :math:`Y = WP`) with
:math:`\theta \in \Omega_\theta = \{\theta_{\min} \le \theta \le \theta_{\max}\}` (7.4).

The package:

* :mod:`~arc_pin.parameters.layout` — :class:`RegressorLayout` and :func:`map_columns`, the column
  map (7.2) that controllers read (the public interface of the fused regressor);
* :mod:`~arc_pin.parameters.space` — :class:`ParameterSpace` and :class:`SpaceRegressor`;
* :mod:`~arc_pin.parameters.kinds` — the presets of :func:`make_parameter_space`.
"""

from arc_pin.parameters.kinds import DEFAULT_PAYLOAD_BOUNDS, PARAM_NAMES, PRESETS, make_parameter_space
from arc_pin.parameters.layout import RegressorLayout, layout_views, map_columns
from arc_pin.parameters.space import ParameterSpace, SpaceRegressor

__all__ = [
    "DEFAULT_PAYLOAD_BOUNDS",
    "PRESETS",
    "PARAM_NAMES",
    "ParameterSpace",
    "RegressorLayout",
    "SpaceRegressor",
    "layout_views",
    "make_parameter_space",
    "map_columns",
]
