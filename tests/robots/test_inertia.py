"""Physical consistency of the simulated bodies and the nearest-consistent repair."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arc_pin import errors
from arc_pin.robots import load_robot
from arc_pin.robots.inertia import (
    check_model_inertias,
    nearest_consistent,
    pseudo_inertia,
    pseudo_inertia_min_eigenvalue,
)


def _inconsistent() -> pin.Inertia:
    # Izz > Ixx + Iyy: violates the triangle inequality
    return pin.Inertia(2.0, np.array([0.1, 0.0, 0.05]), np.diag([0.01, 0.01, 0.05]))


def _box(rng) -> pin.Inertia:
    """A solid box of seeded random mass, size, centre and orientation (consistent by construction)."""
    m, (x, y, z) = rng.uniform(0.5, 5), rng.uniform(0.05, 0.5, 3)
    R = pin.exp3(rng.normal(size=3))
    Ic = R @ np.diag(m / 12 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])) @ R.T
    return pin.Inertia(m, rng.normal(scale=0.2, size=3), Ic)


def test_pseudo_inertia_tuple_form_equals_pinocchio(rng):
    for _ in range(5):
        inertia = _box(rng)
        J = pseudo_inertia((inertia.mass, inertia.lever, inertia.inertia))
        np.testing.assert_allclose(J, pseudo_inertia(inertia), atol=1e-12)
    assert pseudo_inertia_min_eigenvalue(_inconsistent()) < 0


def test_nearest_consistent_is_the_frobenius_projection_on_the_psd_cone(rng):
    bad = _inconsistent()
    fixed, rel = nearest_consistent(bad)
    J, Jc = pseudo_inertia(bad), pseudo_inertia(fixed)
    assert np.linalg.eigvalsh(Jc).min() > -1e-12
    assert rel == pytest.approx(np.linalg.norm(Jc - J) / np.linalg.norm(J))
    assert 0 < rel < 0.5
    # no other consistent pseudo-inertia (seeded random PSD candidates near Jc) is closer to J
    for _ in range(200):
        A = Jc + 0.01 * rng.normal(size=(4, 4))
        lam, V = np.linalg.eigh(0.5 * (A + A.T))
        cand = (V * np.maximum(lam, 0)) @ V.T
        assert np.linalg.norm(cand - J) >= np.linalg.norm(Jc - J) - 1e-12
    # a consistent body is left as it is
    good = _box(rng)
    same, rel0 = nearest_consistent(good)
    assert rel0 < 1e-12 and np.allclose(same.toDynamicParameters(), good.toDynamicParameters(), atol=1e-12)


def test_check_model_inertias_strict_raises_lenient_repairs_in_place():
    model = pin.buildSampleModelManipulator()
    model.inertias[3] = _inconsistent()
    with pytest.raises(errors.InertiaError, match="triangle inequalities"):
        check_model_inertias(model.copy(), strict=True, what="m")
    m = model.copy()
    with pytest.warns(UserWarning, match="relative change"):
        repairs = check_model_inertias(m, strict=False, what="m")
    assert [r.joint for r in repairs] == [model.names[3]]
    assert pseudo_inertia_min_eigenvalue(m.inertias[3]) > -1e-12
    assert check_model_inertias(m, strict=True) == []  # consistent now


def test_lenient_load_repairs_an_inconsistent_moving_link(tmp_path):
    text = """<?xml version="1.0"?><robot name="r"><link name="base"/>
      <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="3" velocity="2"/></joint></robot>"""
    path = tmp_path / "r.urdf"
    path.write_text(text)
    with pytest.raises(errors.InertiaError, match="--lenient"):
        load_robot(path, geometry=False)  # a user path is strict by default
    with pytest.warns(UserWarning, match=r"j1: relative change \d\.\d+e-\d+, mass 1 -> "):
        r = load_robot(path, strict=False, geometry=False)
    assert pseudo_inertia_min_eigenvalue(r.model.inertias[1]) > -1e-12
    (rep,) = r.metadata["inertia_repairs"]
    assert rep["joint"] == "j1" and rep["relative_change"] > 0 and rep["mass_before"] == pytest.approx(1.0)
