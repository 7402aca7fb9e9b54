"""Fuzzing the robot loader: a generated URDF loads or raises an ArcPinError, never anything else.

Random chains of revolute, continuous, prismatic and fixed joints (and floating/planar ones), half
of them with one defect: invalid inertias (negative, zero, NaN, non-numeric, triangle inequality
violated, missing), limits absent, reversed, partial or NaN, mimic tags pointing at existing or
missing joints, missing tags (axis, origin, inertial, child, parent), duplicates, dangling links.
Bounded: ``max_examples`` below, derandomized (the same examples at every run), no deadline.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from arc_pin import load_robot
from arc_pin.errors import ArcPinError

SETTINGS = settings(
    max_examples=200,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def _num(x) -> str:
    return repr(float(x)) if not isinstance(x, str) else x


DEFECTS = (
    "inertia_negative", "inertia_nan", "inertia_text", "inertia_triangle", "inertial_missing",
    "inertia_tag_missing", "mass_zero", "limit_reversed", "limit_zero", "limit_partial", "limit_nan",
    "axis_zero", "axis_nan", "axis_text", "origin_nan", "origin_missing", "axis_missing", "child_missing",
    "parent_missing", "mimic", "mimic_missing_target", "floating", "planar", "duplicate_joint",
    "dangling_child", "all_fixed", "huge_values",
)  # fmt: skip


def _inertial(draw, defect: str | None) -> str:
    if defect == "inertial_missing":
        return ""
    m = draw(st.floats(0.05, 20.0))
    a, b, c = (draw(st.floats(0.02, 1.0)) for _ in range(3))
    inert = [m * (b * b + c * c) / 12, 0.0, 0.0, m * (a * a + c * c) / 12, 0.0, m * (a * a + b * b) / 12]
    m_s = _num(m)
    if defect == "inertia_negative":
        inert[draw(st.sampled_from([0, 3, 5]))] *= -1.0
    elif defect == "inertia_nan":
        inert[draw(st.integers(0, 5))] = float(draw(st.sampled_from(["nan", "inf"])))
    elif defect == "inertia_text":
        m_s = "heavy"
    elif defect == "inertia_triangle":
        inert[0] = inert[3] + inert[5] + 1.0
    elif defect == "mass_zero":
        m_s = draw(st.sampled_from(["0", "-1", "nan"]))
    elif defect == "huge_values":
        m_s, inert = "1e300", [1e300, 0.0, 0.0, 1e300, 0.0, 1e300]
    body = f'<mass value="{m_s}"/><origin xyz="0 0 {_num(draw(st.floats(-0.3, 0.3)))}" rpy="0 0 0"/>'
    if defect != "inertia_tag_missing":
        names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        body += "<inertia " + " ".join(f'{k}="{_num(v)}"' for k, v in zip(names, inert, strict=True)) + "/>"
    return f"<inertial>{body}</inertial>"


def _joint(draw, i: int, defect: str | None) -> str:
    jtype = draw(st.sampled_from(("revolute", "continuous", "prismatic", "revolute", "fixed")))
    jtype = {"floating": "floating", "planar": "planar", "all_fixed": "fixed"}.get(defect or "", jtype)
    parts = []
    if defect != "parent_missing":
        parts.append(f'<parent link="link{i}"/>')
    if defect != "child_missing":
        parts.append(f'<child link="link{i + 1}"/>')
    z = {"origin_nan": "nan", "huge_values": "1e300"}.get(defect or "", _num(draw(st.floats(0.0, 0.5))))
    if defect != "origin_missing":
        parts.append(f'<origin xyz="0 0 {z}" rpy="0 {_num(draw(st.floats(-1.5, 1.5)))} 0"/>')
    axis = {"axis_zero": "0 0 0", "axis_nan": "nan 0 1", "axis_text": "x"}.get(
        defect or "", draw(st.sampled_from(["0 0 1", "1 0 0", "0 1 0", "0 0.6 0.8"]))
    )
    if defect != "axis_missing":
        parts.append(f'<axis xyz="{axis}"/>')
    limit = {
        "limit_reversed": '<limit lower="1.5" upper="-1.5" effort="50" velocity="2"/>',
        "limit_zero": '<limit lower="0" upper="0" effort="0" velocity="0"/>',
        "limit_partial": '<limit effort="10"/>',
        "limit_nan": '<limit lower="nan" upper="1" effort="nan" velocity="2"/>',
    }.get(
        defect or "",
        ""
        if jtype == "continuous" and draw(st.booleans())
        else '<limit lower="-1.5" upper="1.5" effort="50" velocity="2"/>',
    )
    parts.append(limit)
    if defect in ("mimic", "mimic_missing_target") and i > 0:
        target = "j0" if defect == "mimic" else "no_such_joint"
        parts.append(f'<mimic joint="{target}" multiplier="{_num(draw(st.floats(-2, 2)))}" offset="0"/>')
    parts.append(f'<dynamics damping="{_num(draw(st.floats(0, 1)))}" friction="0.1"/>')
    return f'<joint name="j{i}" type="{jtype}">' + "".join(parts) + "</joint>"


@st.composite
def urdf(draw) -> str:
    """A chain of 1-4 joints; with probability 1/2 one defect (of :data:`DEFECTS`) somewhere in it."""
    n = draw(st.integers(1, 4))
    defect = draw(st.sampled_from(DEFECTS)) if draw(st.booleans()) else None
    where = draw(st.integers(0, n - 1)) if defect != "all_fixed" else -1
    links = [
        f'<link name="link{i}">{_inertial(draw, defect if i == where + 1 else None)}</link>'
        for i in range(n + 1)
    ]
    joints = [_joint(draw, i, defect if (i == where or defect == "all_fixed") else None) for i in range(n)]
    if defect == "duplicate_joint":
        joints.append('<joint name="j0" type="fixed"><parent link="link0"/><child link="link1"/></joint>')
    if defect == "dangling_child":
        joints.append(
            f'<joint name="jx" type="revolute"><parent link="link{n}"/><child link="nowhere"/></joint>'
        )
    return '<?xml version="1.0"?><robot name="fuzz">' + "".join(links + joints) + "</robot>"


@SETTINGS
@given(text=urdf())
def test_a_generated_urdf_loads_or_raises_an_arc_pin_error(text):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.urdf"
        path.write_text(text)
        for strict in (True, False):
            try:
                robot = load_robot(path, strict=strict, geometry=False)
            except ArcPinError as exc:
                event(f"strict={strict}: {type(exc).__name__}")
                continue
            event(f"strict={strict}: loaded")
            model = robot.model
            assert robot.nv >= 1 and model.nq == model.nv  # a fixed-base arm of 1-DoF joints
            assert all(
                np.isfinite(model.inertias[i].mass) and model.inertias[i].mass >= 0
                for i in range(1, model.njoints)
            )
