"""DCRC(I)'s final error with the hold design's sampling limit at ω_s/20 and at the general 0.2/ΔT.

Usage: ``python benchmarks/hold_sampling.py [NAME ...] [--t-final S]`` (default: z1, kinova,
talos_arm, ur3; 10 s). Each arm runs ``arc_pin.experiments.run_arm.run(name, "DCRC(I)")`` (the
zoo's run: payload box from ``arm_setup``, true payload m̄/2 or 2 kg, 1 ms, ideal sensing) twice in
one process: with ``arc_pin.control.defaults.HOLD_SAMPLING`` as shipped (1/20: 314 1/s at 1 kHz)
and set to 0.2/(2π), the 0.2/ΔT every other default keeps. Prints eF [rad] and the design's
predicted residual at the worst θ̃ (docs/robots.md, "What limits it").
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("names", nargs="*", default=["z1", "kinova", "talos_arm", "ur3"])
    p.add_argument("--t-final", type=float, default=10.0)
    a = p.parse_args(argv)

    import arc_pin.control.defaults as D
    from arc_pin.experiments.run_arm import run

    shipped = D.HOLD_SAMPLING
    print(f"{'arm':12s} {'limit':>8s} {'eF [rad]':>9s}")
    for name in a.names:
        for label, frac in (("ω_s/20", shipped), ("0.2/ΔT", 0.2 / (2 * np.pi))):
            D.HOLD_SAMPLING = frac
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    rep = run(name, "DCRC(I)", "payload", t_final=a.t_final, progress=False)
            finally:
                D.HOLD_SAMPLING = shipped
            print(f"{name:12s} {label:>8s} {rep.data['eF']:9.4f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
