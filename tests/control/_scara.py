"""The SCARA of (7.80) with its analytic payload regressor (independent of arc_pin.parameters), and
the chapter-7 law built on it: the stand-ins shared by tests/control/test_controller.py and
test_desired.py."""

import numpy as np

from arc_pin.control.controller import ARCController
from arc_pin.control.robust import ModifiedBoundaryLayer
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.trajectories import chapter7_trajectory

C780 = np.array([0.194, 0.0644, 0.0864])  # payload coefficients of (7.80)
PA = np.array([3.1623, 0.1062, 0.17285])  # robot parameters of (7.80)
LO, UP = -1e-5, 10.0 + 1e-5


def scara_W(q, dq, dqr, ddqr):
    """M(q) qr'' + C(q, q') qr' = W [p1, p2, p3] for (7.80)."""
    c, s = np.cos(q[1]), np.sin(q[1])
    return np.array(
        [
            [ddqr[0], ddqr[1], c * (2 * ddqr[0] + ddqr[1]) - s * (dq[1] * dqr[0] + (dq[0] + dq[1]) * dqr[1])],
            [0.0, ddqr[0] + ddqr[1], c * ddqr[0] + s * dq[0] * dqr[0]],
        ]
    )


def scara_regressor(q, dq, dqr, ddqr):
    W = scara_W(q, dq, dqr, ddqr)
    return W @ PA, (W @ C780).reshape(2, 1)


def scara_M(q2, mp=1.0):
    p1, p2, p3 = PA + C780 * mp
    c = np.cos(q2)
    return np.array([[p1 + 2 * p3 * c, p2 + p3 * c], [p2 + p3 * c, p2]])


def scara_law(kind="desired", adaptation="projection", robust=True, integrator=True, theta0=9.0, **kw):
    traj = kw.pop("trajectory", chapter7_trajectory())
    comp = DynamicCompensator.integrator(2, 40.0, 400.0) if integrator else DynamicCompensator.plain(2, 20.0)
    args = dict(
        compensation=kind,
        regressor=scara_regressor,
        theta0=[theta0],
        lower=[LO],
        upper=[UP],
        adaptation=adaptation,
        Gamma=10.0,
        h_f=9.0,
        robust=ModifiedBoundaryLayer(np.diag([60.0, 4.0]), 200.0, 1.0, 0.5) if robust else None,
    )
    if kind == "desired":
        args.update(
            K_x=comp.kx_from_lyapunov(np.r_[1e5, 1e4, 1e5, 1e4] if integrator else np.r_[1e5, 1e4]),
            gamma5=1000.0,
        )
    if "robust_term" in kw:
        args["robust"] = kw.pop("robust_term")
    args.update(kw)
    return ARCController(2, traj, comp, np.diag([100.0, 8.0]), **args)
