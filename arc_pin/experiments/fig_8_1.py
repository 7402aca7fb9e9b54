r"""Reproduction of §8.1.3 (Figs 8.2–8.9): ARC vs DRC, a 2-DOF SCARA sliding on a rigid semicircle.

Set-up of the text [L9990-10110] (DIGEST §10.1.3): the chapter-7 SCARA (M of (7.80), G = 0), tip
position :math:`x = (l_1 c_1 + l_2 c_{12} - d,\ l_1 s_1 + l_2 s_{12})` (8.54) with :math:`d = 0.5` m,
i.e. the circle :math:`\Phi = \lVert x\rVert - R` (8.55), :math:`R = 0.2` m, centred at (0.5, 0) m
in the base frame; :math:`r_p = R\vartheta_s`, :math:`\vartheta_s = \tan^{-1}(x/y)` (8.56); dry
friction :math:`\mu = 0.2` (8.57); true :math:`\theta = [p_1, p_2, p_3] = [3.694, 0.353, 0.363]`;
:math:`n_p = 1, A_p = 0, B_p = 1, C_p = 400, D_p = 40`; :math:`A_f = 10, C_f = 0.001, D_f = 0.01,
K_f = 0.02`, :math:`G_f = 0`; smooth projection (3.54), :math:`\varepsilon_\theta = 0.01`;
:math:`h_s` (8.25) with :math:`\delta_p = 6, \delta_\lambda = 0`; robust term (7.22) with
:math:`\varepsilon_1 = 1, \varepsilon_2 = 0.5, \Delta = 20, K_s = \mathrm{diag}\{100, 100\}`;
:math:`K_\sigma = \mathrm{diag}\{1000, 1000\}`; :math:`\Gamma = \mathrm{diag}\{150, 150, 150, 5\}`,
:math:`l_\theta = 0`; :math:`r_{pd} = -(\pi R/6)(1 + \cos 0.5\pi t)`, :math:`f_{nd} = -15 + 5\cos\pi t`
[N]; sampling 0.005 s; 8 s; second case :math:`\tilde f_r = [5\sin 0.25t;\ 2.5\sin 0.4t]`.

Readings of what the text lost (DIGEST §13):

* **U12** (parameter order): bounds :math:`\theta_{c,max} = [6, 0.6, 0.6, 0.4]` and
  :math:`\hat\theta(0) = [1.8, 0.18, 0.18]` for :math:`[p_1, p_2, p_3]` (the printed lists read in the
  order of the true vector, whose :math:`p_1 = 3.694` would violate the printed :math:`p_1 \le 0.6`).
* **U13** (initial conditions): the arm starts at rest on the circle at :math:`r_{pd}(0)`
  (:math:`\vartheta_s = -60°`, elbow with :math:`q_2 > 0`), holding the pre-load torque
  :math:`J^T D\lambda_d(0)` before :math:`t = 0` (so :math:`\lambda(0) = \lambda_d(0) = -10` N);
  :math:`\hat\mu(0) = 0` (no friction knowledge); :math:`\tilde f_r` is a task-space force added to
  the left side of (8.8).
* **U18**: :math:`r_{pd} = -(\pi R/6)(1 + \cos 0.5\pi t)` (the + sign is out of reach).
* **U20** ((8.47), placement of :math:`\varepsilon_\varpi`): only the requirement
  :math:`\varpi \ge \varepsilon_\varpi > 0` of (8.40) matters; the report evaluates the Case-1 margin
  :math:`\lambda_{min}(I + G_f) - \lVert M_{12}M_{22}^{-1}M_{21}\rVert K_f` along the run.

Plant: RK4 at 0.5 ms, Baumgarte rate 100 rad/s, friction direction smoothed over
:math:`v_s = 10^{-3}` m/s (see :mod:`arc_pin.constrained.plant`).
"""

from __future__ import annotations

import numpy as np

from arc_pin.constrained.controller import ConstrainedARC, MotionForceTrajectory
from arc_pin.constrained.model import ConstrainedModel, robot_with_parameters
from arc_pin.constrained.plant import ConstrainedPlant, simulate_constrained, static_preload
from arc_pin.constrained.surface import Circle
from arc_pin.control.robust import ModifiedBoundaryLayer
from arc_pin.control.sliding import DynamicCompensator
from arc_pin.parameters import make_parameter_space
from arc_pin.robot import load_robot

NAME = "fig-8.1"
DESCRIPTION = "Sec. 8.1.3: ARC vs DRC motion/force control of a SCARA sliding on a rigid semicircle, Figs 8.2-8.9"

R = 0.2
CENTER = (0.5, 0.0)
MU_TRUE = 0.2
THETA_TRUE = (3.694, 0.353, 0.363)
THETA_C0 = (1.8, 0.18, 0.18, 0.0)
THETA_C_MIN = (0.0, 0.0, 0.0, 0.0)
THETA_C_MAX = (6.0, 0.6, 0.6, 0.4)
GAMMA = (150.0, 150.0, 150.0, 5.0)
T_FINAL = 8.0
T_QUICK = 1.0
CONTROL_DT = 0.005
PHYSICS_DT = 5e-4
Q_GUESS = (-0.3, 1.8)


def disturbance_fr(t, q, dq):
    r""":math:`\tilde f_r = [5\sin(0.25t);\ 2.5\sin(0.4t)]` [N] (§8.1.3, second case)."""
    return np.array([5.0 * np.sin(0.25 * t), 2.5 * np.sin(0.4 * t)])


def trajectory() -> MotionForceTrajectory:
    r""":math:`r_{pd} = -(\pi R/6)(1 + \cos 0.5\pi t)` [m] (U18) and :math:`\lambda_d = -15 + 5\cos\pi t` [N]."""
    a = np.pi * R / 6.0
    w = 0.5 * np.pi

    def motion(t):
        return (np.array([-a * (1.0 + np.cos(w * t))]), np.array([a * w * np.sin(w * t)]),
                np.array([a * w * w * np.cos(w * t)]))

    def force(t):
        return np.array([-15.0 + 5.0 * np.cos(np.pi * t)])

    return MotionForceTrajectory(motion, force)


def setup(*, disturbance: bool = False, adapt: bool = True, control_dt: float = CONTROL_DT):
    """The plant, the controller and the initial state of §8.1.3.

    Returns:
        (plant, controller, q0, u_init).
    """
    robot = load_robot("ucb_nsk_scara")
    space = make_parameter_space(robot, "scara_p", include_friction=False)
    surface = Circle(CENTER, R)
    true_robot = robot_with_parameters(robot, space, THETA_TRUE)
    plant = ConstrainedPlant(true_robot, surface, mu=MU_TRUE, baumgarte=100.0, friction_smoothing=1e-3,
                             disturbance=disturbance_fr if disturbance else None)
    model = ConstrainedModel(robot, surface, space, K_f=0.02, G_f=0.0)
    traj = trajectory()
    comp = DynamicCompensator(1, Dz=40.0, Az=[[0.0]], Bz=[[1.0]], Cz=[[400.0]])
    ctrl = ConstrainedARC(model, traj, compensator=comp, A_f=10.0, C_f=0.001, D_f=0.01,
                          K_sigma=np.diag([1000.0, 1000.0]), theta_c0=THETA_C0, lower=THETA_C_MIN,
                          upper=THETA_C_MAX, eps_theta=0.01, gamma=GAMMA, delta_p=6.0, delta_lam=0.0,
                          robust=ModifiedBoundaryLayer(np.array([100.0, 100.0]), delta=20.0, eps1=1.0, eps2=0.5),
                          adapt=adapt, projection="smooth", control_dt=control_dt)
    q0 = plant.kin.configuration(traj.motion(0.0)[0], np.array(Q_GUESS))
    u_init = static_preload(plant, q0, float(traj.force(0.0)[0]))
    return plant, ctrl, q0, u_init


def run(name: str, *, disturbance: bool, t_final: float, control_dt: float = CONTROL_DT,
        physics_dt: float = PHYSICS_DT, progress: bool = False):
    """One closed-loop run of ``"ARC"`` or ``"DRC"``; returns the Result."""
    plant, ctrl, q0, u_init = setup(disturbance=disturbance, adapt=(name == "ARC"), control_dt=control_dt)
    res = simulate_constrained(plant, ctrl, t_final, q0=q0, control_dt=control_dt, physics_dt=physics_dt,
                               u_init=u_init, progress=progress)
    res.meta.update({"controller": name, "disturbance": bool(disturbance)})
    return res
