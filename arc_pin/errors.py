"""One exception hierarchy for arc_pin, rooted at :class:`ArcPinError`.

Every error raised on purpose by arc_pin derives from :class:`ArcPinError`, and its message
says what was found and what was expected. The classes also derive from the matching
built-in exception (``ValueError``, ``FileNotFoundError``, ``KeyError``, ``RuntimeError``) so
that generic handlers keep working.
"""

from __future__ import annotations


class ArcPinError(Exception):
    """Root of every error raised by arc_pin."""


# --- robots -------------------------------------------------------------------------------
class RobotError(ArcPinError):
    """A robot description cannot be loaded or is not physically meaningful."""


class RobotNotFoundError(RobotError, FileNotFoundError):
    """The robot spec names neither a bundled robot, an example-robot-data robot nor a file."""


class URDFError(RobotError, ValueError):
    """The URDF file is malformed or cannot be parsed by Pinocchio."""


class InertiaError(RobotError, ValueError):
    """A mass or inertia is non-finite, non-positive or not physically consistent."""


class JointError(RobotError, ValueError):
    """A joint is malformed: zero axis, lower limit above upper limit, unknown name."""


class XacroError(URDFError):
    """A xacro file cannot be expanded (missing argument, unknown macro, ``$(find pkg)`` without ROS)."""


class MimicJointError(JointError):
    """Mimic joints were asked to be kept: Pinocchio 4.1 cannot simulate or regress them (lock them)."""


class FloatingBaseError(JointError):
    """A floating or planar joint (a mobile base) is not locked: arc_pin simulates fixed-base arms."""


class NoMovingJointError(JointError):
    """The robot has no moving joint (every joint fixed or locked): nothing to control."""


class FrameError(RobotError, KeyError):
    """A frame or joint name does not exist in the model."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0]) if self.args else ""


# --- values and shapes ----------------------------------------------------------------------
class ShapeError(ArcPinError, ValueError):
    """An array has the wrong shape; the message states the expected shape."""


class NonFiniteError(ArcPinError, ValueError):
    """An input contains NaN or infinity where a finite value is required."""


class BoundsError(ArcPinError, ValueError):
    """Parameter bounds are inconsistent (lower >= upper, nominal outside the bounds, ...)."""


class ParameterError(ArcPinError, ValueError):
    """An uncertain-parameter specification is invalid."""


# --- controllers and trajectories -----------------------------------------------------------
class ControllerError(ArcPinError):
    """A controller is misconfigured or misused."""


class UnknownControllerError(ControllerError, KeyError):
    """The controller name is not one of the presets; the message lists the valid names."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class GainError(ControllerError, ValueError):
    """A gain has the wrong shape, is not positive (semi-)definite or not finite."""


class NotResetError(ControllerError, RuntimeError):
    """``step`` was called before ``reset``."""


class TrajectoryError(ArcPinError, ValueError):
    """A trajectory returned values of the wrong shape or non-finite values."""


class InfeasibleError(ArcPinError, ValueError):
    """A run cannot be done within the arm's limits: which joint, when, by how much, what to do.

    Raised by :func:`arc_pin.robots.feasibility.check_feasible` (``force=True`` runs anyway) and by
    :func:`arc_pin.trajectories.exciting_trajectory` when no feasible trajectory exists.
    """


class SystemDefinitionError(ArcPinError, ValueError):
    """A user-supplied nonlinear system (Part I) is inconsistent: shapes, degree, bounds."""


# --- simulation -----------------------------------------------------------------------------
class SimulationError(ArcPinError, RuntimeError):
    """A simulation cannot be set up or run."""


class TimingError(SimulationError, ValueError):
    """Sampling periods are inconsistent (physics_dt must divide control_dt exactly, ...)."""


class StiffPlantError(TimingError):
    """The plant's fastest mode needs more integration sub-steps per control period than allowed."""


class DivergenceError(SimulationError):
    """The simulated state or a signal became non-finite or exceeded the divergence guard.

    Attributes:
        t: time [s] at which the divergence was detected.
        signal: name of the offending signal.
    """

    def __init__(self, message: str, *, t: float | None = None, signal: str | None = None):
        super().__init__(message)
        self.t = t
        self.signal = signal


class ResultFileError(ArcPinError, ValueError):
    """A saved result file is missing, corrupt or from an incompatible version."""


# --- viewer and experiments -----------------------------------------------------------------
class ViewerError(ArcPinError, RuntimeError):
    """The Meshcat viewer cannot be started or is used after ``close``."""


class UnknownExperimentError(ArcPinError, KeyError):
    """The experiment name is not registered; the message lists the valid names."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


# --- sweeps ------------------------------------------------------------------------------------
class SweepError(ArcPinError, RuntimeError):
    """A sweep cannot run: a bad backend option, a missing optional package, an unreadable store."""


class SweepSpecError(SweepError, ValueError):
    """A sweep specification (TOML or Python) names an unknown field or gives a bad value."""
