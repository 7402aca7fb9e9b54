"""The Viewer API without a browser: playback at the real time base, overlays, named errors, lifetime."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arc_pin.errors import FrameError, NonFiniteError, ShapeError, TimingError, ViewerError
from arc_pin.viz import Viewer


def test_play_at_real_time_base_and_overlays(robot, probe):
    with Viewer(robot) as v:
        res = probe.fake_result(robot.model.nq)
        # the estimate drives the payload's size
        v.play(res, payload_mass=np.linspace(0.0, robot.payload.mass, len(res.t)))
        with pytest.raises(ShapeError):
            v.play(res, payload_mass=np.ones(3))
        v.play(res, trail=False)  # the actual path in full instead of growing
        duration = v.play(res, speed=2.0)
        assert math.isclose(duration, (res.t[-1] - res.t[0]) / 2.0)
        np.testing.assert_allclose(v.q, res.q[-1])
        ee = v.ee_positions(res.q)
        assert ee.shape == (len(res.t), 3) and np.all(np.isfinite(ee))
        name = v.add_force_arrow(robot.tip_frame, [0.0, 0.0, -20.0])
        v.display(res.q[0])  # arrows follow their frame
        v.remove_force_arrow(name)
        v.display_ghost(res.qd[0])
        v.display_ghost(None)
        v.set_visible("ground", False)
        cell = v.jupyter_cell()
        assert v.url in cell.data and "<iframe" in v._repr_html_()
        assert "srcdoc" in v.jupyter_cell(static=True).data
        assert repr(v).startswith("<arc_pin.viz.Viewer 'ucb_nsk_scara' nq=2 http://127.0.0.1:")


def test_ee_positions_are_the_tip_frame_by_forward_kinematics(robot, probe):
    import pinocchio as pin

    res = probe.fake_result(robot.model.nq, n=5)
    data = robot.model.createData()
    fid = robot.model.getFrameId(robot.tip_frame)
    expect = []
    for q in res.q:
        pin.framesForwardKinematics(robot.model, data, q)
        expect.append(data.oMf[fid].translation.copy())
    with Viewer(robot, ghost=False) as v:
        np.testing.assert_allclose(v.ee_positions(res.q), expect, atol=1e-12)


def test_bad_input_is_a_named_error(robot, probe):
    nq = robot.model.nq
    with Viewer(robot, ghost=False) as v:
        other = probe.fake_result(nq + 5, meta={"robot": "panda"})
        with pytest.raises(ShapeError, match=f"nq = {nq}.*'panda'"):
            v.play(other)
        bad = probe.fake_result(nq)
        bad.q[3, 0] = np.nan
        with pytest.raises(NonFiniteError):
            v.play(bad)
        backwards = probe.fake_result(nq)
        backwards.t = backwards.t[::-1].copy()
        with pytest.raises(TimingError):
            v.play(backwards)
        with pytest.raises(ShapeError):
            v.display(np.zeros(nq + 1))
        with pytest.raises(NonFiniteError):
            v.display(np.full(nq, np.inf))
        with pytest.raises(FrameError):
            v.add_force_arrow("no_such_frame", [1.0, 0.0, 0.0])
        with pytest.raises(ShapeError):
            v.add_force_arrow(robot.tip_frame, [1.0, 0.0])
        with pytest.raises(ViewerError):
            v.play(probe.fake_result(nq), speed=0.0)
        with pytest.raises(ViewerError, match="ghost=False"):
            v.display_ghost(np.zeros(nq))
        with pytest.raises(ViewerError, match="part must be one of"):
            v.set_visible("everything", False)
        with pytest.raises(ShapeError):
            v.frame_camera(direction=(0.0, 0.0, 0.0))
        with pytest.raises(ShapeError):
            v.show_path(np.zeros((1, 3)))
    with pytest.raises(ViewerError, match="expects a Robot"):
        Viewer(42)


def test_use_after_close_is_a_viewer_error(robot, probe):
    v = Viewer(robot, ghost=False)
    pid = v.server_pid
    v.close()
    v.close()  # idempotent
    assert v.closed
    for call in (
        lambda: v.display(np.zeros(robot.model.nq)),
        lambda: v.url,
        lambda: v.play(probe.fake_result(robot.model.nq)),
        lambda: v.static_html(),
        lambda: v.add_force_arrow(robot.tip_frame, [0, 0, 1.0]),
        lambda: v.screenshot(),
    ):
        with pytest.raises(ViewerError, match="closed"):
            call()
    assert "closed" in v._repr_html_()
    assert not probe.alive(pid)


def test_failed_constructor_leaves_no_server(robot, probe):
    class Broken:
        name, model = "broken", robot.model
        collision_model = payload = None

        @property
        def visual_model(self):
            raise RuntimeError("geometry exploded")

    with pytest.raises(RuntimeError, match="exploded"):
        Viewer(Broken())
    assert probe.servers() == []


def test_viewer_is_closed_when_garbage_collected(robot, probe):
    import gc

    v = Viewer(robot, ghost=False)
    pid = v.server_pid
    del v
    gc.collect()
    assert not probe.alive(pid)


def test_an_example_robot_data_wrapper_is_drawn_from_its_own_geometry():
    import example_robot_data as erd

    wrapper = erd.load("double_pendulum")  # a pinocchio RobotWrapper: model, visual_model, collision_model
    with Viewer(wrapper, ghost=False) as v:
        assert [g.name for g in v.visual_model.geometryObjects] == [
            g.name for g in wrapper.visual_model.geometryObjects
        ]
        v.display(np.array([0.4, -0.7]))
        np.testing.assert_allclose(v.q, [0.4, -0.7])
