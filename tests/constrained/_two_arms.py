"""The §8.2 two-SCARA system and a grasp-consistent state, shared by the multi-arm test modules."""

from __future__ import annotations

import numpy as np

from arc_pin.constrained.model import robot_with_parameters
from arc_pin.constrained.multiarm import MultiArmSystem
from arc_pin.experiments import sec_8_2
from arc_pin.parameters import make_parameter_space
from arc_pin.robots import load_robot

TH1, TH2, M0 = np.array(sec_8_2.THETA_ARM1), np.array(sec_8_2.THETA_ARM2), 2.0


def two_arm_system() -> MultiArmSystem:
    """Two SCARAs with the sec-8.2 parameters holding a 2 kg object."""
    robot = load_robot("ucb_nsk_scara")
    sp = make_parameter_space(robot, "scara_p", include_friction=False)
    arms = [robot_with_parameters(robot, sp, TH1), robot_with_parameters(robot, sp, TH2)]
    return MultiArmSystem(arms, sec_8_2.BASES, M0, [sp, sp])


def consistent_state(sy, rate=(0.1, -0.2)):
    """(q, dq, evaluated state) with both grasps moving together (D dq = 0)."""
    q = sy.configuration(np.array([0.41, 0.29]), np.array(sec_8_2.Q_GUESS))
    s = sy.evaluate(q, np.zeros(sy.ns))
    dq = s.Jq_inv @ np.concatenate((np.zeros(sy.m), rate))
    return q, dq, sy.evaluate(q, dq)
