r"""What a sweep runs: :class:`RunSpec` (one simulation, a pure function of its fields), :class:`SweepSpec`.

A sweep is the product of the listed values of some fields (``[grid]``), optionally times
``samples`` seeded random draws of others (``[random]``), over a ``[base]`` run:

.. code-block:: toml

    t_final = 10.0            # any RunSpec field at the top level goes into the base run
    samples = 20              # number of random draws (default 1: no draw)
    seed = 0                  # seed of the draws (numpy.random.default_rng(seed))

    [grid]                    # the product of these lists
    controller = ["DCARC", "ASMC"]
    payload_kg = [0.5, 1.0, 1.5]

    [random]                  # one draw per sample, shared by every grid point
    friction_scale = { uniform = [0.5, 1.5], per_joint = 2 }
    cutoff_hz = { uniform = [50.0, 250.0] }

Every draw is made when the sweep is expanded and written into the run's fields, so a stored run
says exactly what was simulated. A run is identified by :meth:`RunSpec.key`, the first 16 hex
digits of the SHA-256 of its canonical JSON (sorted keys, no whitespace): the same run always has
the same key, in any process and on any machine.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.errors import SweepSpecError

__all__ = ["RunSpec", "SweepSpec", "load_spec", "SETUPS", "RUN_FIELDS"]

#: how a run builds its controller: the §7.4.2 gains of Table 7.1 (SCARA only), or the default rule
#: of :func:`~arc_pin.control.presets.make_controller` on any arm with run_arm's payload box and
#: exciting trajectory (:func:`~arc_pin.experiments.run_arm.arm_setup`).
SETUPS = ("table-7.1", "arm")


@dataclass(frozen=True)
class RunSpec:
    r"""One simulation of a sweep; every field is JSON data, the run is a pure function of them.

    Attributes:
        controller: a preset name of :data:`~arc_pin.control.presets.PRESET_NAMES`.
        robot: a name or URDF path for :func:`~arc_pin.robots.load_robot`.
        setup: one of :data:`SETUPS`.
        t_final: horizon T_f [s] (a multiple of 1 ms).
        gains: gain keywords replacing the setup's (see :func:`~arc_pin.control.presets.make_controller`).
        lower, upper: the parameter box Ω_θ of the payload [kg] (None = the setup's).
        payload_kg: the true payload of the plant [kg] (None = the setup's: 1 kg for table-7.1).
        friction_scale: factor on the plant's viscous and Coulomb friction (scalar or per joint).
        cutoff_hz: cut-off of the first-order velocity filter [Hz] (None = the setup's 100 Hz).
        position_noise_std: std of the Gaussian encoder noise [rad] before quantization.
        velocity_noise_std: std of the Gaussian noise on the measured velocity [rad/s].
        disturbance: amplitude d_A [N·m] of the torque disturbance
            :math:`d_j(t) = d_A \sin(2\pi f_d t + \phi_j)` added on every joint (0 = none).
        disturbance_hz: its frequency f_d [Hz]; the phases :math:`\phi_j` are drawn from ``seed``.
        seed: seed of the sensor noise and the disturbance phases (and of run_arm's trajectory).
        keep_every: store every ``keep_every``-th sample of the run's arrays (1 = all).
    """

    controller: str = "DCARC"
    robot: str = "ucb_nsk_scara"
    setup: str = "table-7.1"
    t_final: float = 10.0
    gains: dict = field(default_factory=dict)
    lower: float | None = None
    upper: float | None = None
    payload_kg: float | None = None
    friction_scale: Any = 1.0
    cutoff_hz: float | None = None
    position_noise_std: float = 0.0
    velocity_noise_std: float = 0.0
    disturbance: float = 0.0
    disturbance_hz: float = 1.0
    seed: int = 0
    keep_every: int = 10

    def __post_init__(self):
        if self.setup not in SETUPS:
            raise SweepSpecError(f"setup must be one of {SETUPS}, got {self.setup!r}")
        if not isinstance(self.gains, dict):
            raise SweepSpecError(f"gains must be a table of gain keywords, got {type(self.gains).__name__}")
        for name in ("t_final", "position_noise_std", "velocity_noise_std", "disturbance", "disturbance_hz"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise SweepSpecError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.t_final <= 0:
            raise SweepSpecError(f"t_final must be > 0 [s], got {self.t_final!r}")
        scale = np.asarray(self.friction_scale, dtype=float)
        if scale.ndim > 1 or not np.all(np.isfinite(scale)) or np.any(scale < 0):
            raise SweepSpecError(
                f"friction_scale must be >= 0 (scalar or per joint), got {self.friction_scale!r}"
            )
        for name in ("payload_kg", "cutoff_hz"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(float(v)) and float(v) >= 0):
                raise SweepSpecError(f"{name} must be None or a finite number >= 0, got {v!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise SweepSpecError(f"seed must be an integer >= 0, got {self.seed!r}")
        if not isinstance(self.keep_every, int) or self.keep_every < 1:
            raise SweepSpecError(f"keep_every must be an integer >= 1, got {self.keep_every!r}")

    def to_dict(self) -> dict:
        """The fields as JSON data (NumPy values converted to Python ones)."""
        return json.loads(json.dumps(asdict(self), default=_plain))

    def canonical(self) -> str:
        """Canonical JSON: sorted keys, no whitespace, floats as Python's shortest repr."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    def key(self) -> str:
        """Stable identity of the run: the first 16 hex digits of SHA-256(:meth:`canonical`)."""
        return hashlib.sha256(self.canonical().encode()).hexdigest()[:16]

    @classmethod
    def from_dict(cls, data: dict) -> RunSpec:
        """A RunSpec from :meth:`to_dict`'s output; an unknown key is a SweepSpecError."""
        unknown = sorted(set(data) - set(RUN_FIELDS))
        if unknown:
            raise SweepSpecError(f"unknown run fields {unknown}; expected some of {list(RUN_FIELDS)}")
        return cls(**data)


#: the fields of a :class:`RunSpec`
RUN_FIELDS = tuple(f.name for f in fields(RunSpec))


def _plain(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON data: {type(x).__name__}")


def _draw(rng: np.random.Generator, name: str, law) -> Any:
    """One draw of ``law``: ``{uniform = [a, b], per_joint = n}``, ``{choice = [...]}`` or a list (choice)."""
    if isinstance(law, list):
        law = {"choice": law}
    if not isinstance(law, dict) or len(set(law) & {"uniform", "choice", "loguniform"}) != 1:
        raise SweepSpecError(
            f"random.{name} must be {{uniform = [a, b]}}, {{loguniform = [a, b]}} or {{choice = [...]}} "
            f"(optionally with per_joint = n), got {law!r}"
        )
    n = law.get("per_joint")
    size = None if n is None else int(n)
    if "choice" in law:
        values = list(law["choice"])
        if not values:
            raise SweepSpecError(f"random.{name}.choice is empty")
        idx = rng.integers(len(values), size=size)
        return values[int(idx)] if size is None else [values[int(i)] for i in idx]
    kind = "uniform" if "uniform" in law else "loguniform"
    lo, hi = (float(v) for v in law[kind])
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi) or (kind == "loguniform" and lo <= 0):
        raise SweepSpecError(f"random.{name}.{kind} must be [a, b] with a <= b (a > 0 for loguniform)")
    x = rng.uniform(lo, hi, size) if kind == "uniform" else np.exp(rng.uniform(np.log(lo), np.log(hi), size))
    return float(x) if size is None else [float(v) for v in x]


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: the product of ``grid`` × ``samples`` draws of ``random``, over the ``base`` run.

    Attributes:
        base: RunSpec fields shared by every run.
        grid: field -> list of values; the sweep has every combination.
        random: field -> a law (``{uniform = [a, b], per_joint = n}``, ``{loguniform = [a, b]}``,
            ``{choice = [...]}``); one draw per sample, the same for every grid point.
        samples: number of draws (>= 1).
        seed: seed of the draws. Sample ``s`` uses ``default_rng([seed, s])``, so the first draws
            do not change when ``samples`` grows.
        seed_per_sample: if true (default), each sample's run gets ``seed = base seed + s`` too
            (sensor noise and disturbance phases differ between samples).
    """

    base: dict = field(default_factory=dict)
    grid: dict = field(default_factory=dict)
    random: dict = field(default_factory=dict)
    samples: int = 1
    seed: int = 0
    seed_per_sample: bool = True

    def __post_init__(self):
        for part in ("base", "grid", "random"):
            bad = sorted(set(getattr(self, part)) - set(RUN_FIELDS))
            if bad:
                raise SweepSpecError(f"{part}: unknown run fields {bad}; expected some of {list(RUN_FIELDS)}")
        both = sorted(set(self.grid) & set(self.random))
        if both:
            raise SweepSpecError(f"fields {both} are both in grid and random; give each one once")
        for k, v in self.grid.items():
            if not isinstance(v, list) or not v:
                raise SweepSpecError(f"grid.{k} must be a non-empty list, got {v!r}")
        if not isinstance(self.samples, int) or self.samples < 1:
            raise SweepSpecError(f"samples must be an integer >= 1, got {self.samples!r}")

    def runs(self) -> list[RunSpec]:
        """Every run of the sweep, sample-major (all grid points of sample 0 first); validated."""
        base = RunSpec(**self.base)
        names = list(self.grid)
        out = []
        for s in range(self.samples):
            rng = np.random.default_rng([self.seed, s])
            drawn = {k: _draw(rng, k, law) for k, law in self.random.items()}
            if self.seed_per_sample and self.samples > 1:
                drawn.setdefault("seed", base.seed + s)
            for values in itertools.product(*(self.grid[k] for k in names)):
                out.append(replace(base, **drawn, **dict(zip(names, values, strict=True))))
        return out

    @property
    def varied(self) -> list[str]:
        """The fields that change between runs (the grid's and the random ones)."""
        return [*self.grid, *self.random]

    def to_dict(self) -> dict:
        """JSON data that :meth:`from_dict` reads back."""
        return json.loads(json.dumps(asdict(self), default=_plain))

    @classmethod
    def from_dict(cls, data: dict) -> SweepSpec:
        """A sweep from a TOML/JSON table: RunSpec fields at the top level go into ``base``."""
        data = dict(data)
        base = dict(data.pop("base", {}))
        for k in list(data):
            if k in RUN_FIELDS and k != "seed":
                base[k] = data.pop(k)
        known = {"grid", "random", "samples", "seed", "seed_per_sample"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise SweepSpecError(
                f"unknown sweep keys {unknown}; expected run fields {list(RUN_FIELDS)} or {sorted(known)}"
            )
        return cls(base=base, **data)


def load_spec(path: str | os.PathLike) -> SweepSpec:
    """Read a sweep from a TOML file (see the module docstring); SweepSpecError on a bad file."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise SweepSpecError(f"sweep spec {p} does not exist; expected a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError(f"sweep spec {p} is not valid TOML: {exc}") from None
    return SweepSpec.from_dict(data)
