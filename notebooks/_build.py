"""Write the notebooks of ``notebooks/`` (without outputs) from the cell sources below.

Run ``python notebooks/_build.py`` after editing; commit the ``.ipynb`` files. Every notebook reads
``ARC_PIN_QUICK=1`` (set by ``tests/test_notebooks.py``) to use the short horizon, and every
viewer cell closes its viewer in the last cell (no Meshcat server is left behind).
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = '''import os
import tempfile
from pathlib import Path

import numpy as np
from IPython.display import Image, display

QUICK = os.environ.get("ARC_PIN_QUICK") == "1"   # set by the test suite: short horizons
FIG_DIR = Path(tempfile.mkdtemp(prefix="arc_pin_nb_"))


def show(fig):
    """Display a matplotlib Figure inline as PNG (works with any matplotlib backend)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    display(Image(data=buf.getvalue()))'''

SHOW_FIGURES = """for f in report.figures:
    display(Image(filename=str(f)))"""


def nb(cells: list[tuple[str, str]]) -> nbformat.NotebookNode:
    book = new_notebook()
    book.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    book.metadata["language_info"] = {"name": "python"}
    for kind, src in cells:
        book.cells.append(new_markdown_cell(src) if kind == "md" else new_code_cell(src))
    return book


def md(s: str) -> tuple[str, str]:
    return ("md", s.strip("\n"))


def code(s: str) -> tuple[str, str]:
    return ("code", s.strip("\n"))


# ------------------------------------------------------------------------------------------------
FIRST_ORDER = [
    md(r"""
# 1 · ARC on a first-order system (chapter 2)

Yao's thesis in one line: **adaptive robust control = deterministic robust control + projected
parameter adaptation**. Chapter 2 shows it on the simplest plant (2.1)–(2.3):

$$\dot x = \theta^T\varphi(x,t) + \Delta(x,t) + u,\qquad
  \theta\in\Omega_\theta=[\theta_{min},\theta_{max}],\quad |\Delta|\le\delta .$$

Three controllers of `arc_pin.theory.first_order.FirstOrderController`:

* **DRC** (sliding mode with a smooth robust term, (2.4)–(2.23)): a fixed estimate, guaranteed transient
  and final accuracy, but the error never goes to zero;
* **AC** (2.24)–(2.25): certainty equivalence + gradient adaptation, no robust term — exact when
  $\Delta = 0$, but no guarantee with a disturbance;
* **ARC** (2.34)–(2.37): the DRC law with the *projected* estimate $\hat\theta_\pi$ and $h$ widened by
  $\varepsilon_\theta$: the DRC guarantee (Theorem 4 A, the bound (2.19)) **and** asymptotic tracking
  when $\Delta = 0$ (Theorem 4 B).
"""),
    code(
        SETUP
        + """

from arc_pin.plots.common import new_figure
from arc_pin.theory.first_order import FirstOrderController, FirstOrderSystem, theorem2_bound
from arc_pin.simulation import simulate

T_FINAL = 4.0 if QUICK else 10.0   # [s]"""
    ),
    md(r"""
The plant: $\varphi(x,t) = [x^2, \sin t]$, true $\theta = (1, -0.5)$ inside
$\Omega_\theta = [0, 2]\times[-1, 1]$, and a disturbance $\Delta = 0.5\sin 5t + 0.3\cos x$ with the
known bound $\delta = 0.8$. The desired trajectory is $x_d = \sin t$; the run starts from
$x(0) = 0.6$ (a real transient) with the estimate at the corner $\hat\theta(0) = (2, 1)$ of $\Omega_\theta$.
"""),
    code("""THETA = np.array([1.0, -0.5])
system = FirstOrderSystem(lambda x, t: np.array([x * x, np.sin(t)]),
                          theta_min=[0.0, -1.0], theta_max=[2.0, 1.0], delta=0.8)


def desired(t):
    return np.sin(t), np.cos(t)            # x_d, dx_d/dt


def disturbance(x, t):
    return 0.5 * np.sin(5 * t) + 0.3 * np.cos(x)   # |Delta| <= 0.8 = delta


K, EPS = 3.0, 0.05                          # k [1/s], accuracy eps of the robust term
common = dict(k=K, gamma=[20.0, 20.0], theta_hat0=[2.0, 1.0], dt=1e-3)


def controllers():
    return {"DRC": FirstOrderController(system, desired, mode="DRC", eps=EPS, **common),
            "AC": FirstOrderController(system, desired, mode="AC", **common),
            "ARC": FirstOrderController(system, desired, mode="ARC", eps=EPS, eps_theta=0.2, **common)}


def run_all(d):
    return {name: simulate(system.as_plant(THETA, d), c, T_FINAL, x0=[0.6], physics_dt=c.dt / 2,
                           divergence_limit=1e8, stop_on_divergence=False)
            for name, c in controllers().items()}


with_d = run_all(disturbance)
without_d = run_all(None)
for case, runs in (("with disturbance", with_d), ("without disturbance", without_d)):
    for name, r in runs.items():
        e = r.x[:, 0] - np.sin(r.t)
        print(f"{case:20s} {name:4s} max|e| = {np.abs(e).max():.4f}   "
              f"|e| over the last second = {np.abs(e[r.t > r.t[-1] - 1]).max():.5f}   "
              f"theta_hat(T) = {np.round(r.theta_hat[-1], 3)}")"""),
    md(r"""
### Tracking errors

With the disturbance, AC has no robust term and its error swings widely; DRC and ARC keep the
guaranteed accuracy. Without disturbance ARC's error becomes smaller than DRC's (Theorem 4 B:
asymptotic tracking, slow here because of the moderate adaptation rate); DRC's estimate is fixed,
so its error does not shrink (compare the printed errors over the last second; set `QUICK = False`
for the 10 s run).
"""),
    code("""fig, axes = new_figure(1, 2, figsize=(11, 3.6), sharex=False)
for ax, (title, runs) in zip(axes[0], (("with disturbance", with_d), ("without disturbance", without_d))):
    for (name, r), ls in zip(runs.items(), ("-", "--", "-.")):
        ax.plot(r.t, r.x[:, 0] - np.sin(r.t), ls, label=name)
    ax.set(title=f"tracking error e = x - x_d, {title}", xlabel="t [s]", ylabel="e", ylim=(-0.35, 0.65))
    ax.grid(alpha=0.3)
    ax.legend()
show(fig)"""),
    md(r"""
### The guaranteed transient (2.19)

Theorem 2/4 A: with $V_s = \tfrac12 z^2$,
$V_s(t) \le e^{-2kt}V_s(0) + \int_0^t e^{-2k(t-\nu)}\varepsilon(\nu)\,d\nu$
whatever the disturbance and the estimate. `theorem2_bound` evaluates the right-hand side; the
simulated ARC and DRC stay under it.
"""),
    code("""fig, axes = new_figure(1, 1, figsize=(7, 3.6))
ax = axes[0, 0]
for name, ls in (("ARC", "-"), ("DRC", "--")):
    r = with_d[name]
    Vs = 0.5 * r.z[:, 0] ** 2
    ax.semilogy(r.t, Vs, ls, label=f"{name}: V_s = z²/2")
    bound = theorem2_bound(r.t, Vs[0], K, r.signals["eps"][:, 0])
    assert np.all(Vs <= bound * 1.01 + 1e-6), name       # the guarantee holds on this run
ax.semilogy(r.t, bound, "k:", label="bound (2.19)")
ax.set(xlabel="t [s]", ylabel="V_s", title="ARC/DRC stay below the bound (2.19), with disturbance")
ax.grid(alpha=0.3)
ax.legend()
show(fig)"""),
    md(r"""
### Parameter estimates

The projection keeps ARC's $\hat\theta_\pi$ inside $\Omega_\theta$ (the smooth projection (2.30)
allows a margin $\varepsilon_\theta$); AC's estimate is free to wander when the disturbance acts.
"""),
    code("""fig, axes = new_figure(1, 2, figsize=(11, 3.4), sharex=False)
for i, ax in enumerate(axes[0]):
    for name, ls in (("AC", "--"), ("ARC", "-")):
        r = with_d[name]
        ax.plot(r.t, r.signals["theta_hat_pi"][:, i] if name == "ARC" else r.theta_hat[:, i], ls, label=name)
    ax.axhline(THETA[i], color="k", lw=0.7, label="true")
    ax.axhspan(system.theta_min[i], system.theta_max[i], color="g", alpha=0.08, label="Ω_θ")
    ax.set(title=f"estimate of θ{i + 1} (with disturbance)", xlabel="t [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
show(fig)"""),
]

# ------------------------------------------------------------------------------------------------
BACKSTEPPING = [
    md(r"""
# 2 · SISO backstepping ARC (chapter 3, Figs 3.1–3.9)

Section 3.5 compares ARC, DRC and AC on the semi-strict feedback plant (3.52)

$$\dot x_1 = x_2 + \theta_1 x_1^2 + d_1\sin(r_1x_2),\qquad
  \dot x_2 = u + \theta_2(x_1^2+x_2^2)\sin^3 t + d_2\cos(r_2x_1x_2)$$

for three disturbance levels $d_1 = d_2 \in \{0, 0.02, 2\}$, tracking $y_d = 0.1\sin(0.5\pi t)$.
The controllers are built symbolically by `arc_pin.theory.backstepping` (the recursive design of
§3.3, with sympy for the partial derivatives); `experiments.get("fig-3")` runs the nine cases,
checks the dissertation's claims and draws Figs 3.1–3.9.
"""),
    code(
        SETUP
        + """

from arc_pin import experiments
from arc_pin.plots.common import new_figure"""
    ),
    code("""fig3 = experiments.get("fig-3")
report = fig3.reproduce(FIG_DIR, quick=QUICK, progress=False, sensitivity=not QUICK)
print(report.text)"""),
    md("The figures, in the dissertation's numbering:"),
    code(SHOW_FIGURES),
    md(r"""
### A closer look: the error $z_1 = y - y_d$ for the small disturbance

AC is exact without disturbance but loses accuracy as soon as $d \ne 0$; ARC keeps DRC's
guaranteed bound and adds the adaptation's accuracy.
"""),
    code("""fig, axes = new_figure(1, 1, figsize=(7, 3.6))
ax = axes[0, 0]
for m, ls in (("ARC", "-"), ("DRC", "--"), ("AC", "-.")):
    r = report.results[f"0.02/{m}"]
    ax.plot(r.t, r.z[:, 0], ls, label=m)
ax.set(xlabel="t [s]", ylabel="z1", title="tracking error, d1 = d2 = 0.02")
ax.grid(alpha=0.3)
ax.legend()
show(fig)"""),
]

# ------------------------------------------------------------------------------------------------
MIMO = [
    md(r"""
# 3 · MIMO ARC (chapter 6, Figs 6.1–6.13)

Chapter 6 extends the backstepping ARC to MIMO semi-strict feedback systems; §6.3 compares ARC, DRC
and AC on the two-input plant (6.40)–(6.41) with $\theta_1\in[-1, 1]$, $\theta_2\in[10, 15]$ (true
$\theta = (1, 14)$), tracking $y_d = [\sin(0.5\pi t);\ 0.5\sin(1.2\pi t)]$, for $d = 0$, $d = 2$, and
a less rich $y_d$ (case ``exp``). The controllers come from `arc_pin.theory.mimo`;
`experiments.get("fig-6")` runs the nine cases, checks the dissertation's claims (the report
prints PASS/FAIL beside each; with the short horizon of the test suite some final-accuracy
claims are only indicative) and draws Figs 6.1–6.13.
"""),
    code(
        SETUP
        + """

from arc_pin import experiments
from arc_pin.plots.common import new_figure"""
    ),
    code("""fig6 = experiments.get("fig-6")
report = fig6.reproduce(FIG_DIR, quick=QUICK, progress=False, sensitivity=not QUICK)
print(report.text)"""),
    md("The figures, in the dissertation's numbering:"),
    code(SHOW_FIGURES),
    md(r"""
### Tracking error norm with the disturbance $d = 2$

DRC's estimate is fixed, so only its robust feedback fights the disturbance; ARC adds the projected
adaptation on top and ends with the smallest error.
"""),
    code("""fig, axes = new_figure(1, 1, figsize=(7, 3.6))
ax = axes[0, 0]
for m, ls in (("ARC", "-"), ("DRC", "--"), ("AC", "-.")):
    r = report.results[f"2/{m}"]
    ax.plot(r.t, np.linalg.norm(r.signals["e"], axis=1), ls, label=m)
ax.set(xlabel="t [s]", ylabel="||e||", title="tracking error norm, d1 = d2 = 2")
ax.grid(alpha=0.3)
ax.legend()
show(fig)"""),
]

# ------------------------------------------------------------------------------------------------
SCARA = [
    md(r"""
# 4 · The UCB/NSK SCARA and Table 7.1 (chapter 7)

Chapter 7 ran ten trajectory-tracking controllers on a two-link direct-drive SCARA carrying an unknown
payload (true ≈ 1 kg, estimate starting at 9 kg). `arc_pin` rebuilds the experiment in simulation:
the SCARA model (7.80) in Pinocchio (bundled as `ucb_nsk_scara`), encoder quantization
(153,600 counts/rev), 1 ms sampling, torque saturation, joint friction; the ten controllers are
presets of one composable ARC law (`make_controller`).
"""),
    code(
        SETUP
        + """

from arc_pin import experiments, load_robot
from arc_pin.plots.common import plot_estimates, plot_tracking_errors
from arc_pin.viz import Viewer"""
    ),
    md("## The robot"),
    code("""robot = load_robot("ucb_nsk_scara")
print(robot)
print("joints:", robot.joint_names, " effort limits [N·m]:", robot.effort_limit)"""),
    md(r"""
## Table 7.1

`reproduce(quick=True)` uses a 1.5 s horizon (the indexes are then not comparable with the
dissertation's 10 s); set `QUICK = False` above for the full run (about ten seconds on two cores).
"""),
    code("""table = experiments.get("table-7.1")
report = table.reproduce(FIG_DIR, quick=QUICK, progress=False)
print(report.text)"""),
    md("## Figures 7.3–7.11"),
    code(SHOW_FIGURES),
    md("## Payload estimates of the adaptive controllers (cf. Fig. 7.8)"),
    code("""adaptive = {n: report.results[n] for n in ("DCARC", "ASMC", "DCAL", "SLAC")}
fig, ax = plot_estimates(adaptive, true_value=table.TRUE_PAYLOAD, ylabel="payload estimate [kg]",
                         title="payload estimate (true 1 kg, start 9 kg)")
show(fig)
fig, axes = plot_tracking_errors({n: report.results[n] for n in ("DCARC", "DCRC(I)")})
show(fig)"""),
    md(r"""
## 3D playback

The viewer serves a Meshcat scene on 127.0.0.1. `play` animates the run at its real time base in
the browser (the ghost is the desired trajectory, blue/red lines the desired/actual tip paths, the
orange sphere the payload, sized by DCARC's estimate). Open `viewer.url` in a browser or use the
inline cell below.
"""),
    code("""plant = table.plant_robot()                 # the SCARA with its (true) 1 kg payload
viewer = Viewer(plant)
dcarc = report.results["DCARC"]
duration = viewer.play(dcarc, payload_mass=dcarc.theta_hat[:, 0])
print(f"viewer at {viewer.url}, animation of {duration:.1f} s")
viewer.jupyter_cell()"""),
    md("Close the viewer when done (this ends its Meshcat server):"),
    code("""viewer.close()"""),
]

# ------------------------------------------------------------------------------------------------
OWN_ARM = [
    md(r"""
# 5 · Your own arm: an unknown payload on the Panda

The same ARC law works on any URDF arm. The worked case is the Franka Panda of example-robot-data
(7 joints; `load_robot` also takes a URDF path, or any example-robot-data name):

1. load the arm (the controller's *nominal* model, without payload);
2. build the true plant: the same arm carrying a 2 kg payload the controller does not know;
3. declare what is uncertain: θ = the payload mass, within the default bounds of the `"payload"`
   parameter space, [0, 10] kg (`make_parameter_space`);
4. pick a controller: **DCARC** (desired compensation ARC) against **DCRC(I)** (the same law without
   adaptation);
5. simulate, compare the §7.4.1 indexes, and watch the estimate converge in the 3D view.
"""),
    code(
        SETUP
        + """

from arc_pin import load_robot, make_controller, make_parameter_space, simulate, tracking_indexes
from arc_pin.experiments.run_arm import arm_trajectory
from arc_pin.plots.common import plot_estimates, plot_torques, plot_tracking_errors
from arc_pin.viz import Viewer

T_FINAL = 3.0 if QUICK else 10.0   # [s]
PAYLOAD_KG = 2.0"""
    ),
    code("""robot = load_robot("panda")                 # nominal model: no payload
print(robot, "\\nURDF:", robot.urdf_path)
print("tip frame:", robot.tip_frame, " effort limits [N·m]:", robot.effort_limit)
plant = robot.with_payload_mass(PAYLOAD_KG)  # the "real" arm: payload at the tip frame
print("true payload:", plant.payload)"""),
    md(r"""
A URDF path works the same way (here the gripper's finger joints are kept, so the arm has 9 joints):
"""),
    code("""print(load_robot(robot.urdf_path))"""),
    md(r"""
The desired trajectory is a seeded multi-sine inside the joint limits (persistently exciting for the
payload); θ = payload mass with the default bounds of the `"payload"` parameter space.
"""),
    code("""trajectory = arm_trajectory(robot)
space = make_parameter_space(robot, "payload")
print("theta:", space.names, " bounds:", space.lower, space.upper)

results = {}
for name in ("DCARC", "DCRC(I)"):
    controller = make_controller(name, robot, trajectory, space, theta0=np.zeros(1))
    results[name] = simulate(plant, controller, T_FINAL)
    ix = tracking_indexes(results[name], t_final_window=min(3.0, 0.3 * T_FINAL))
    print(f"{name:8s} eM = {ix['eM']:.4f} rad  eF = {ix['eF']:.4f} rad  L2[e] = {ix['L2e']:.4f} rad  "
          f"cu = {ix['cu']:.2f}")
print(f"DCARC payload estimate at T: {results['DCARC'].theta_hat[-1, 0]:.3f} kg (true {PAYLOAD_KG} kg)")"""),
    code("""fig, axes = plot_tracking_errors(results)
show(fig)
fig, ax = plot_estimates({"DCARC": results["DCARC"]}, true_value=PAYLOAD_KG, ylabel="payload estimate [kg]")
show(fig)
fig, axes = plot_torques(results)
show(fig)"""),
    md(r"""
## Watch it in 3D

The orange sphere at the hand is the payload, drawn with the size of DCARC's *estimate*: it grows from
nothing towards the true 2 kg while the arm tracks the trajectory (translucent ghost: desired motion).
"""),
    code("""viewer = Viewer(plant)
dcarc = results["DCARC"]
viewer.play(dcarc, payload_mass=dcarc.theta_hat[:, 0])
print(viewer.url)
viewer.jupyter_cell()"""),
    md("Forces can be drawn too (used by the force-control chapters), e.g. the payload's weight:"),
    code("""viewer.add_force_arrow(plant.tip_frame, [0.0, 0.0, -9.81 * PAYLOAD_KG])
viewer.display(dcarc.q[-1])"""),
    code("""viewer.close()"""),
]

# ------------------------------------------------------------------------------------------------
FORCE = [
    md(r"""
# 6 · Force control: contact, two arms, unknown stiffness (chapter 8)

Chapter 8 carries ARC from free motion to contact. On a rigid frictional surface
$\Phi(x) = 0$ (§8.1) the task coordinates are $r = [r_f; r_p]$: the normal direction, where the
multiplier $\lambda$ (the normal force, $<0$ when pushing) is controlled, and the tangent
coordinate $r_p$ along the surface, where the motion is controlled. What ARC adds over a plain
hybrid force/motion controller:

* **a force sliding mode** (8.18)–(8.20) with filtered and integral action on
  $e_f = \lambda - \lambda_d$,
  $$\dot z_f = -\alpha_f z_f + \alpha_f e_f,\quad I_f = \int_0^t e_f\,d\nu,\quad
    \sigma_f = C_f z_f + D_f I_f,\quad C_f\alpha_f + D_f = K_f ,$$
  so that the force loop is a PI-type loop with a *low* proportional gain
  ($K_f = 0.02$, $G_f = 0$ in §8.1.3). The force/input relation is static and, as the
  dissertation notes after (8.53), a sampled implementation needs $\lambda_{max}(G_f) < 1$ whatever
  the sampling rate; the integral part removes the steady force error;
* **one adaptation law driven by motion *and* force errors**: $\sigma = [\sigma_f; \sigma_p]$
  enters $\dot{\hat\theta}_c = -\Gamma Y_c^T\sigma$ (8.44), with $\theta_c = [\theta; \mu]$ the
  robot parameters *and* the friction coefficient (Property 6, (8.13));
* **the robust term and the projection of chapter 7**, so the guaranteed transient and final
  accuracy hold whatever the estimates do; switching adaptation off leaves the DRC used for comparison.

§8.2 applies the same law to two arms holding an object (the internal force is the force channel,
the object mass joins $\theta$); §8.3 replaces the rigid surface by a wall of unknown stiffness
$f_n = K_e(r_f - r_{fe})$ and adapts the compliance $1/K_e$ in a backstepping design.
The dissertation simulates §8.1 only; `sec-8.2` and `sec-8.3` are demonstrations designed in
`arc_pin` (see `docs/chapter8_2.md`, `docs/chapter8_3.md`).

With `ARC_PIN_QUICK=1` (the test suite) every run is short (0.5–0.6 s instead of 4–8 s), so the
claims about the long-horizon behaviour are reported `n/a`, not judged; set `QUICK = False` for the
full runs (about 2 min on two cores).
"""),
    code(
        SETUP
        + """

from arc_pin import experiments
from arc_pin.constrained import Circle
from arc_pin.plots.common import new_figure
from arc_pin.viz import Viewer


def show_files(report, *stems):
    \"\"\"Display the report's figures whose file names start with one of ``stems``.\"\"\"
    for f in report.figures:
        if f.stem.startswith(stems):
            display(Image(filename=str(f)))"""
    ),
    md(r"""
## §8.1.3 · The SCARA sliding on a rigid semicircle (fig-8.1)

The UCB/NSK SCARA (true $[p_1, p_2, p_3] = [3.694, 0.353, 0.363]$, estimates starting at about
half) slides along the circle of radius 0.2 m centred at (0.5, 0) m with Coulomb friction
$\mu = 0.2$ (estimated from $\hat\mu(0) = 0$), tracking $r_{pd} = -(\pi R/6)(1+\cos 0.5\pi t)$ and
$\lambda_d = -15 + 5\cos\pi t$ N, sampled at 5 ms, without and with the task-space disturbance
$\tilde f_r = [5\sin 0.25t;\ 2.5\sin 0.4t]$ N.
"""),
    code("""fig81 = experiments.get("fig-8.1")
report81 = fig81.reproduce(FIG_DIR / "fig-8.1", quick=QUICK, progress=False)
print(report81.text)"""),
    md(r"""
Over the 0.5 s of a quick run the estimates have hardly moved from their initial values, so DRC's
error can be the smaller one there; the comparison is a claim about the second half of the 8 s run
(`n/a` above). The full run (`QUICK = False`, numbers in `docs/chapter8.md`) gives ARC a late RMS
$e_p$ about 5× and $e_f$ about 1.6× smaller than DRC's without disturbance.

ARC vs DRC: position error $e_p$ (Fig. 8.2), force error $e_f$ (Fig. 8.3), the interaction and
friction forces (Fig. 8.4) and ARC's projected estimates (Fig. 8.5), all without disturbance:
"""),
    code("""show_files(report81, "fig_8_2", "fig_8_3", "fig_8_4", "fig_8_5")"""),
    md(r"""
### The friction-reversal spikes

At each motion reversal ($t = 2, 4, 6$ s) the Coulomb friction $\mu|\lambda|$ changes sign. The
law sees the sign of $\dot r_p$ only at the 5 ms samples, so the force error jumps there, for ARC
and DRC alike (adaptation does not anticipate a discontinuity). The quick run above ends before the
first reversal, so in quick mode ARC and DRC are run here to $t = 2.4$ s; the full run is used as is.
`jump_evidence` compares the peak $|e_f|$ within 0.25 s of a reversal with its RMS elsewhere.
"""),
    code("""if QUICK:
    spikes = {c: fig81.run(c, disturbance=False, t_final=2.4) for c in ("ARC", "DRC")}
else:
    spikes = {c: report81.results[f"nominal/{c}"] for c in ("ARC", "DRC")}
for c, r in spikes.items():
    for j in fig81.jump_evidence(r):
        print(f"{c}: t = {j['t']:g} s  friction flips: {j['friction_flips']}  "
              f"peak |e_f| = {j['peak_e_f']:.2f} N = {j['ratio']:.0f} x the RMS elsewhere "
              f"({j['rms_e_f_elsewhere']:.3f} N)")

fig, axes = new_figure(2, 1, figsize=(9, 5.2))
for (c, r), ls in zip(spikes.items(), ("-", "--")):
    axes[0, 0].plot(r.t, r.internal["e_f"][:, 0], ls, label=c)
    axes[1, 0].plot(r.t, r.internal["friction"][:, 0], ls, label=c)
for ax, ylabel in zip(axes[:, 0], ("force error e_f [N]", "friction force [N]")):
    for tr in fig81.REVERSALS:
        if tr <= spikes["ARC"].t[-1]:
            ax.axvline(tr, color="k", lw=0.6, ls=":")
    ax.set(ylabel=ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
axes[1, 0].set(xlabel="t [s]")
axes[0, 0].set(title="force error and friction force around the motion reversals (dotted)")
show(fig)"""),
    md(r"""
## §8.3 · Force tracking on a wall of unknown stiffness (sec-8.3)

The SCARA pushes on the wall $x = 0.45$ m of true stiffness $K_e = 2\cdot10^4$ N/m while its
estimate starts 4× too soft ($\hat K_e(0) = 5\cdot10^3$ N/m); the robot parameters and the contact
friction are unknown too. Four cases: ARC, DRC (no adaptation), the exact stiffness, and ARC with a
moving wall and force-sensor noise ("ARC-disturbed").
"""),
    code("""sec83 = experiments.get("sec-8.3")
report83 = sec83.reproduce(FIG_DIR / "sec-8.3", quick=QUICK, progress=False)
print(report83.text)"""),
    md("The stiffness estimate moving towards the true value, and the force error:"),
    code("""show_files(report83, "sec_8_3_stiffness", "sec_8_3_force_error")"""),
    md(r"""
## §8.2 · Two arms holding an object (sec-8.2)

Two SCARAs (bases 0.8 m apart) carry a 2 kg object along a figure-eight while squeezing it with
about 10 N; the controlled force is the internal force $f_{int} = (f_{e1} - f_{e2})/\sqrt2$, and
$\theta$ holds both arms' parameters and the object mass (estimated from 0.5 kg).
"""),
    code("""sec82 = experiments.get("sec-8.2")
report82 = sec82.reproduce(FIG_DIR / "sec-8.2", quick=QUICK, progress=False)
print(report82.text)
show_files(report82, "sec_8_2")"""),
    md(r"""
## Verdicts

Every claim each experiment checks, with its status (`n/a`: not judged on a quick run because it is
about the long-horizon behaviour):
"""),
    code("""verdicts = [("fig-8.1", ch["check"], ch["status"]) for ch in report81.data["checks"]]
for rep in (report83, report82):
    verdicts += [(rep.name, k, s) for k, s in rep.data["check_status"].items()]
for name, claim, status in verdicts:
    print(f"{name:8s} {status.upper():5s} {claim}")
counts = {s: sum(v[2] == s for v in verdicts) for s in ("pass", "fail", "n/a")}
print(counts)"""),
    md(r"""
## 3D: the SCARA on its semicircle, with the measured normal force

The §8.1 ARC run at its largest force spike (a motion reversal): the blue line is the half
of the circle the tip slides on (drawn at the tip's height), the red line the tip's path, the red
arrow the normal force the tip applies to the surface, $F_n = \lambda\,\nabla\Phi$ ($\lambda<0$:
pointing into the circle), and the blue arrow the desired one, $\lambda_d\nabla\Phi$ (same scale,
2 cm per N). The camera looks down on the plane of motion.
"""),
    code("""arc_run = spikes["ARC"]
surface = Circle(fig81.CENTER, fig81.R)
viewer = Viewer("ucb_nsk_scara")
tip = viewer.robot.tip_frame
path = viewer.ee_positions(arc_run.q[::10])       # tip positions (world) [m]
theta = np.linspace(-np.pi / 2, np.pi / 2, 91)     # the half of the circle the tip slides on
circle = np.array([[*surface.point([fig81.R * th]), path[0, 2]] for th in theta])
viewer.show_path(circle, name="surface", color=0x1E6EE0, linewidth=4.0)
viewer.show_path(path, name="tip")

e_f = arc_run.internal["e_f"][:, 0]
k = int(np.argmax(np.where(arc_run.t > 1.0, np.abs(e_f), 0.0)))   # the largest spike (a reversal)
x_tip = viewer.ee_positions(arc_run.q[[k]])[0]
normal = surface.gradient(x_tip[:2])              # outward unit normal of the circle
lam, lam_d = arc_run.internal["lam"][k, 0], arc_run.internal["lam_d"][k, 0]
viewer.display(arc_run.q[k])
viewer.frame_camera(direction=(0.1, -0.25, 1.0), target=(0.35, 0.1, path[0, 2]), distance=0.8)
viewer.add_force_arrow(tip, [*(lam * normal), 0.0], name="measured", scale=0.02)     # 2 cm per N
viewer.add_force_arrow(tip, [*(lam_d * normal), 0.0], name="desired", scale=0.02, color=0x1E6EE0)
print(f"t = {arc_run.t[k]:.2f} s: lambda = {lam:.2f} N (desired {lam_d:.2f} N), "
      f"|Phi| = {abs(surface.phi(x_tip[:2])):.1e} m; viewer at {viewer.url}")
viewer.jupyter_cell()"""),
    md("Close the viewer when done (this ends its Meshcat server):"),
    code("""viewer.close()"""),
]

NOTEBOOKS = {
    "01_first_order_arc.ipynb": FIRST_ORDER,
    "02_siso_backstepping.ipynb": BACKSTEPPING,
    "03_mimo_arc.ipynb": MIMO,
    "04_scara_table_7_1.ipynb": SCARA,
    "05_your_own_arm.ipynb": OWN_ARM,
    "06_force_control.ipynb": FORCE,
}


def main(argv: list[str]) -> int:
    names = argv or list(NOTEBOOKS)
    for name in names:
        path = HERE / name
        nbformat.write(nb(NOTEBOOKS[name]), path)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
