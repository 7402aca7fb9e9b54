r"""The three small protocols every closed loop in arc_pin is built from.

One sampled-data loop (:func:`arc_pin.simulate`) runs chapter 7 (a free arm), Part I (a state-space
plant :math:`\dot x = f(t, x, u)`) and chapter 8 (an arm in contact, or two arms and an object)
because each of them is a :class:`Plant` driven by a :class:`Controller` through a
:class:`Measurement`:

.. code-block:: text

    t_k:  y_k = sensor(plant.measure())        what the controller sees (quantized, filtered, ...)
          u_k = controller.step(t_k, y_k)      held on [t_k, t_k+1) (zero-order hold)
          plant.step(t_k, u_k, ΔT)             the plant integrates over one control period

``Measurement`` is a named tuple so that building one per period costs a tuple, not an object.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

__all__ = ["Measurement", "Controller", "Plant", "state_of"]


class Measurement(NamedTuple):
    r"""What a plant's sensors give the controller at one sampling instant.

    Attributes:
        q: measured configuration (nq,) [rad or m] of an arm; for a Part I state-space plant the
            measured state :math:`x` (n,).
        dq: measured velocity (nv,) [rad/s or m/s]; ``None`` for a state-space plant.
        force: measured contact or internal forces [N, N·m] (chapter 8), else ``None``.
    """

    q: np.ndarray
    dq: np.ndarray | None = None
    force: np.ndarray | None = None


def state_of(y) -> np.ndarray:
    r"""The measured state of a state-space plant: ``y.q`` of a :class:`Measurement`, or ``y`` itself.

    A Part I controller's ``step(t, y)`` takes the measurement the loop gives it or, called by hand,
    the state :math:`x` as an array; either way this returns :math:`x` as a flat float array.
    """
    return np.asarray(y.q if isinstance(y, Measurement) else y, dtype=float).reshape(-1)


@runtime_checkable
class Controller(Protocol):
    r"""A sampled-data controller: ``reset`` once, then one ``step`` per control period.

    ``step(t_k, y_k)`` returns the input :math:`u_k` held on :math:`[t_k, t_{k+1})` and advances the
    controller's own states (compensator, estimates, adapted gains) to :math:`t_{k+1}`.
    ``signals()`` returns the internal signals *of the last step* (before the advance), e.g.
    ``{"theta_hat": ..., "z": ...}``; each keeps its shape over a run, and the loop records them.
    A controller may also have ``signal_vector()``, the same values packed into one float vector in
    key order (as :meth:`~arc_pin.control.controller.ARCController.signal_vector` gathers them from
    its state); the loop then calls it instead of ``signals()`` after the first sample, where it
    checks the two agree.
    """

    control_dt: float

    def reset(self, t0: float, y: Measurement) -> None: ...  # noqa: D102

    def step(self, t: float, y: Measurement) -> np.ndarray: ...  # noqa: D102

    def signals(self) -> Mapping[str, np.ndarray]: ...  # noqa: D102


@runtime_checkable
class Plant(Protocol):
    r"""A simulated physical system: true state, one integration over a held input, its sensors.

    ``reset(t0, state0)`` sets the true state (``None``: the plant's own default);
    ``saturate(u)`` is the input the actuators really deliver for a command :math:`u` (effort
    limits; the loop calls it once per control period and records both); ``step(t, u, dt)``
    integrates over :math:`[t, t + dt]` with the delivered :math:`u` held (friction and disturbances
    are the plant's business; the loop calls it ``control_dt / physics_dt`` times per period);
    ``measure()`` returns the outputs at the current state: the *true* joint state (the joint
    encoders' model, :class:`~arc_pin.simulation.sensors.Sensor`, is applied by the loop) and, for a
    plant in contact, what its force sensor reads (a plant may model that sensor's seeded noise,
    e.g. the chapter-8 plants' ``force_noise_std``); the loop calls it exactly once per sample.
    ``state`` is the true state as a flat copy (readable from construction on: ``isinstance`` reads
    every member).

    Two optional methods are used by :func:`arc_pin.simulate` when a plant has them:
    ``record(t, y, reference) -> Mapping[str, array]``, further signals of the sample (after the
    controller's step; e.g. the true contact force, task errors against ``reference``, and ``qd`` /
    ``dqd`` if the plant knows a joint-space reference), and ``describe() -> dict``, JSON-able
    settings for the result's ``meta`` (read at the end of the run).
    """

    nu: int

    def reset(self, t0: float, state0: object = None) -> None: ...  # noqa: D102

    def saturate(self, u: np.ndarray) -> np.ndarray: ...  # noqa: D102

    def step(self, t: float, u: np.ndarray, dt: float) -> None: ...  # noqa: D102

    def measure(self) -> Measurement: ...  # noqa: D102

    @property
    def state(self) -> np.ndarray: ...  # noqa: D102
