r"""Typed, validated options of :func:`~arc_pin.control.presets.make_controller`.

One frozen dataclass, :class:`ControllerOptions`, with a field per setting, grouped by the part of
the law it configures. Every field defaults to ``None``, meaning "the default rule"
(:mod:`arc_pin.control.defaults` and the module docstring of :mod:`arc_pin.control.presets`).
Matrices accept a scalar, a per-joint diagonal (n,) or a full (n, n) matrix; their shape is
checked against the robot by ``make_controller``, their values here.

The keyword form ``make_controller(..., K_sigma=..., Gamma=...)`` is sugar for
``options=ControllerOptions(K_sigma=..., Gamma=...)``; an unknown name is a
:class:`~arc_pin.errors.GainError` that lists the valid ones (:func:`from_keywords`).

Example::

    from arc_pin.control.options import ControllerOptions
    opts = ControllerOptions(omega_sigma=15.0, lambda_theta=1.0)
    ctrl = make_controller("DCARC", robot, traj, "payload", options=opts)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from arc_pin.errors import GainError

__all__ = ["ControllerOptions", "from_keywords", "FIELD_NAMES"]


@dataclass(frozen=True)
class ControllerOptions:
    """Settings of one chapter-7 controller; ``None`` = the default rule."""

    # --- sliding variable and compensator (7.9)-(7.12), Remark 21 -------------------------------
    omega_sigma: float | None = None
    """Corner ω_σ [rad/s] of the compensator (default 20): k_p = 2ω_σ, k_i = ω_σ² or D_z = ω_σ."""
    kp: Any = None
    """Integrator compensator's k_p [1/s] (scalar or (n,))."""
    ki: Any = None
    """Integrator compensator's k_i [1/s²] (scalar or (n,))."""
    Dz: Any = None
    """Plain sliding variable's D_z [1/s] (σ = ė + D_z e)."""
    compensator: Any = None
    """A ready :class:`~arc_pin.control.sliding.DynamicCompensator` (replaces the four above)."""

    # --- linear feedback (7.11), (7.35) ----------------------------------------------------------
    K_sigma: Any = None
    """K_σ [N·m·s/rad]: scalar, (n,) or (n, n) s.p.d."""
    K_x: Any = None
    """K_x (n, n_c + n) [N·m/rad, N·m/(rad·s)] of (7.11)."""
    Q_sigma: Any = None
    """Q_σ of the Lyapunov equation that gives K_x = B_σᵀ P_σ (instead of K_x)."""
    gamma5: float | None = None
    """γ5 [N·m·s/rad³] of the nonlinear damping γ5‖x_σ‖²σ."""

    # --- parameters and adaptation (7.24), (7.28), (7.36) -----------------------------------------
    space: Any = None
    """A :class:`~arc_pin.parameters.ParameterSpace` (overrides make_controller's ``uncertain``)."""
    theta0: Any = None
    """θ̂(0) (p,) in the units of the space (kg for the payload)."""
    lower: Any = None
    """θ_min (p,)."""
    upper: Any = None
    """θ_max (p,)."""
    eps_theta: Any = None
    """ε_θ of the projection's boundary layer (default 1e-5, units of θ)."""
    adaptation: str | None = None
    """``"projection"``, ``"smooth"``, ``"gradient"`` or ``"off"`` (default: the preset's)."""
    Gamma: Any = None
    """Adaptation rate Γ (scalar, (p,) or (p, p)) [units of θ² per N·m·rad/s·s]."""
    lambda_theta: float | None = None
    """Target decay rate [1/s] of the estimate that sets the default Γ (default 2)."""

    # --- robust term (7.22) ---------------------------------------------------------------------
    robust: Any = None
    """A ready robust-term object (replaces Ks, delta, eps1, eps2)."""
    Ks: Any = None
    """K_s [N·m·s/rad] of the linear part of (7.22)."""
    delta: float | None = None
    """Δ [N·m·rad/s] of (7.22)."""
    eps1: float | None = None
    """ε1 [N·m] of (7.22) (default 1)."""
    eps2: float | None = None
    """ε2 [-] of (7.22) (default 0.5)."""
    h_f: float | None = None
    """Bound h_f [N·m] of the lumped disturbance f̃."""

    # --- model-free and gain-adaptive laws (7.48), (7.55), (7.66) ----------------------------------
    f_c: Any = None
    """Fixed compensation f_c [N·m] (n,) of NPID."""
    K0: Any = None
    """Initial adaptive gain θ_K(0) [1/s with shape, N·m·s/rad without]."""
    rate_K: Any = None
    """Γ'_θK of the gain law."""
    leak_K: Any = None
    """Γ''_θK (leakage) of the gain law."""
    gamma5_0: float | None = None
    """γ̂5(0)."""
    rate_gamma5: float | None = None
    """Γ'_γ."""
    leak_gamma5: float | None = None
    """Γ''_γ."""
    fc0: Any = None
    """f̂_c(0) [N·m] (PIDAC)."""
    rate_fc: Any = None
    """Γ'_f (PIDAC)."""
    leak_fc: Any = None
    """Γ''_f (PIDAC)."""
    shape: Any = "inertia"
    """Gain shape of the adaptive gains: ``"inertia"`` (M_g^{1/2} diag(θ_K) M_g^{1/2}, default),
    ``"diagonal"`` (the dissertation's diagonal gains) or an s.p.d. (n, n) matrix."""

    # --- limits and the default rule ---------------------------------------------------------------
    torque_limit: Any = None
    """Saturation [N·m] (n,) (default: the robot's effort limits; 0 or missing = none)."""
    velocity_cutoff_hz: float | None = None
    """Cut-off [Hz] of the velocity filter the controller will see; caps the default rates."""

    def __post_init__(self):
        for name in ("omega_sigma", "lambda_theta", "delta", "eps1", "eps2", "velocity_cutoff_hz"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise GainError(f"{name} must be a positive finite number; got {v!r}")
        for name in ("gamma5", "h_f", "gamma5_0", "rate_gamma5", "leak_gamma5"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise GainError(f"{name} must be a finite number >= 0; got {v!r}")
        if self.adaptation is not None and self.adaptation not in _ADAPTATIONS:
            raise GainError(f"adaptation must be one of {_ADAPTATIONS}; got {self.adaptation!r}")
        if isinstance(self.shape, str) and self.shape not in ("inertia", "diagonal"):
            raise GainError(f"shape must be 'inertia', 'diagonal' or an (n, n) matrix; got {self.shape!r}")
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, (list, tuple, np.ndarray)) and not _all_finite(v):
                raise GainError(f"{f.name} must be finite; got {v!r}")

    def given(self) -> dict[str, Any]:
        """The fields that are set, as make_controller's keyword dict (shape in its keyword form)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}
        shape = out.pop("shape")
        if not isinstance(shape, str):
            out["shape"] = shape
        elif shape == "diagonal":
            out["shape"] = None
        return out


_ADAPTATIONS = ("projection", "smooth", "gradient", "off")

#: the valid option names, in declaration order
FIELD_NAMES = tuple(f.name for f in fields(ControllerOptions))


def _all_finite(v) -> bool:
    try:
        return bool(np.all(np.isfinite(np.asarray(v, dtype=float))))
    except (TypeError, ValueError):
        return True  # objects (a compensator, a space) are checked where they are used


def from_keywords(base: ControllerOptions | None = None, /, **keywords) -> ControllerOptions:
    """Options from ``make_controller``'s keyword form, on top of ``base``.

    ``shape=None`` is the keyword form of ``shape="diagonal"``.

    Raises:
        GainError: an unknown name (the message lists the valid ones) or an invalid value.
    """
    unknown = sorted(set(keywords) - set(FIELD_NAMES))
    if unknown:
        raise GainError(f"unknown option(s) {unknown}; valid options: {', '.join(FIELD_NAMES)}")
    if "shape" in keywords and keywords["shape"] is None:
        keywords["shape"] = "diagonal"
    return replace(base or ControllerOptions(), **keywords)
