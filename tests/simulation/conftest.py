"""Local fixtures of the simulation tests: small arms and a PD + gravity-compensation controller."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest


def planar_two_link(
    *, armature=(0.0, 0.0), damping=(0.0, 0.0), friction=(0.0, 0.0), effort=(245.0, 39.2), vertical_axes=True
) -> pin.Model:
    """A 2-link arm with link lengths 0.36 m / 0.24 m (the SCARA's spacing).

    vertical_axes=True: both joints about z, gravity along -z (G = 0, like Fig. 7.1);
    False: both joints about y so that gravity acts (a double pendulum).
    """
    model = pin.Model()
    Joint = pin.JointModelRZ if vertical_axes else pin.JointModelRY
    lengths, masses = (0.36, 0.24), (10.6, 4.85)
    parent, placement = 0, pin.SE3.Identity()
    for i, (ell, m) in enumerate(zip(lengths, masses, strict=True)):
        jid = model.addJoint(parent, Joint(), placement, f"joint{i + 1}")
        com = np.array([ell / 2, 0.0, 0.0])
        rot = np.diag([0.01, m * ell**2 / 12, m * ell**2 / 12]) + 1e-3 * np.eye(3)
        inertia = pin.Inertia(m, com, rot)
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent, placement = jid, pin.SE3(np.eye(3), np.array([ell, 0.0, 0.0]))
    model.armature[:] = armature
    model.damping[:] = damping
    model.friction[:] = friction
    model.effortLimit[:] = effort
    model.velocityLimit[:] = 10.0
    model.lowerPositionLimit[:] = -np.pi
    model.upperPositionLimit[:] = np.pi
    return model


class PDGravity:
    """Tiny PD + computed feed-forward (rnea on a nominal model) controller for the loop tests."""

    def __init__(self, model: pin.Model, trajectory, kp=400.0, kd=40.0, control_dt=1e-3, feedforward=True):
        self.model, self.data = model, model.createData()
        self.trajectory, self.nv, self.control_dt = trajectory, model.nv, control_dt
        self.kp, self.kd, self.feedforward = kp, kd, feedforward
        self.theta_hat = np.zeros(1)
        self._k = None

    def reset(self, t0, q, dq):
        self._k = 0
        self.theta_hat = np.zeros(1)

    def step(self, t, q, dq):
        qd, dqd, ddqd = self.trajectory(t)
        self._k += 1
        self.theta_hat = np.array([float(t)])  # a recognisable "estimate": the time it was computed
        ff = (
            pin.rnea(self.model, self.data, qd, dqd, ddqd)
            if self.feedforward
            else pin.computeGeneralizedGravity(self.model, self.data, q)
        )
        return ff - self.kp * (q - qd) - self.kd * (dq - dqd)

    def state(self):
        return {"calls": np.array([float(self._k)]), "last_error": np.zeros((2, 1))}


@pytest.fixture
def two_link():
    return planar_two_link


@pytest.fixture
def pd_controller():
    return PDGravity
