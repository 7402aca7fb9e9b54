"""Playback: the frame schedule, the result checks, and ``--view`` playing the robot that was simulated."""

from __future__ import annotations

import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from arc_pin.errors import ShapeError, ViewerError
from arc_pin.viz import frame_samples, robot_of_result, serve_results
from arc_pin.viz.playback import trail_chunks


def erd_urdf(name: str) -> Path:
    """The .urdf file of an example-robot-data robot in its share folder (found by the package)."""
    import example_robot_data as erd
    from example_robot_data.robots_loader import getModelPath

    cls = erd.ROBOTS[name]
    sub = os.path.join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    return Path(os.path.normpath(os.path.join(getModelPath(sub), sub)))


def test_frames_show_the_sample_at_the_real_time_base():
    t = np.arange(50) * 0.02  # 0 .. 0.98 s
    idx, fps, duration = frame_samples(t, 2.0, 30.0, 6000)
    assert fps == 30.0 and duration == pytest.approx(0.49)
    # frame i at wall time i/30 s shows simulated time 2 i/30 s: the nearest sample is round(i/15 / 0.02)
    np.testing.assert_array_equal(idx, np.rint(np.arange(15) * (2.0 / 30.0) / 0.02).astype(int))
    # too many frames: the frame rate drops so that the run still lasts duration seconds
    idx, fps, duration = frame_samples(t, 0.01, 30.0, 100)
    assert len(idx) == 100 and fps == pytest.approx(99 / 98.0) and idx[0] == 0 and idx[-1] == 49


@pytest.mark.parametrize("n_frames", [2, 3, 100, 101, 102, 6000])
def test_trail_pieces_cover_the_path_and_lag_the_tip_by_less_than_one_piece(n_frames):
    pieces = trail_chunks(n_frames, max_chunks=100)
    assert 1 <= len(pieces) <= 100
    starts, stops = np.array(pieces).T
    assert starts[0] == 0 and stops[-1] == n_frames - 1
    np.testing.assert_array_equal(starts[1:], stops[:-1])  # consecutive pieces share an end point
    k = int(np.max(stops - starts))
    for i in range(n_frames):  # at frame i the pieces revealed so far (stop <= i) end within k frames of i
        shown = stops[stops <= i]
        reach = int(shown.max()) if len(shown) else 0
        assert 0 <= i - reach < k
    assert trail_chunks(1) == []


def test_serve_results_plays_and_leaves_no_server(robot, probe):
    res = probe.fake_result(robot.model.nq, n=10, dt=0.01, meta={"robot": robot.name})
    lines: list[str] = []
    serve_results(
        {"a": res, "part-one": SimpleNamespace(t=res.t, q=res.t)}, robot=robot, speed=10.0, max_cycles=2,
        pause_s=0.0, echo=lines.append,
    )  # fmt: skip
    assert lines[0].startswith("arc-pin: Meshcat viewer at http://127.0.0.1:")
    assert lines[1:] == ["arc-pin: playing a"] * 2  # a 1-D q (Part I) is not a robot motion
    assert probe.servers() == []
    with pytest.raises(ViewerError, match="no playable"):
        serve_results({"x": object()}, robot=robot)


def test_a_result_of_another_robot_is_one_named_error_before_any_server(panda, probe):
    """The old `--view` bug: 9 columns against 7 printed "skipping" in a busy loop; now one ShapeError."""
    nine = probe.fake_result(9, n=5, meta={"robot": "panda"})
    lines: list[str] = []
    with pytest.raises(ShapeError, match="9 columns.*nq = 7"):
        serve_results({"DCARC": nine}, robot=panda, echo=lines.append)
    assert lines == [] and probe.servers() == []


def test_robot_of_a_result_comes_from_its_meta():
    # the Panda simulated by name has its fingers locked: its meta's urdf_path is the 9-joint file
    panda = robot_of_result(SimpleNamespace(meta={"robot": "panda", "urdf_path": str(erd_urdf("panda"))}))
    assert panda.model.nq == 7
    assert robot_of_result(SimpleNamespace(meta={"robot": "ucb_nsk_scara"})).model.nq == 2
    path = erd_urdf("ur5")
    ur5 = robot_of_result(SimpleNamespace(meta={"robot": path.stem, "urdf_path": str(path)}))
    assert ur5.model.nq == 6 and Path(ur5.urdf_path).resolve() == path.resolve()
    # the recipe the loader records (robot.metadata["load_options"]) rebuilds the same model
    locked = {
        "robot": "ur5",
        "load_options": {"lock_joints": {"shoulder_lift_joint": [0.0]}, "strict": False},
    }
    assert robot_of_result(SimpleNamespace(meta=locked)).model.nq == 5
    with pytest.raises(ViewerError, match="cannot tell which robot"):
        robot_of_result(SimpleNamespace(meta={}))
    with pytest.raises(ViewerError, match="no_such_robot_xyz"):
        robot_of_result(SimpleNamespace(meta={"robot": "no_such_robot_xyz"}))


@pytest.mark.parametrize("spec", ["panda", "ur5", "ur5 URDF path"])
def test_arc_pin_run_view_plays_the_very_robot_simulated(spec, monkeypatch, capsys, probe):
    """`arc-pin run --robot X --view`, bounded (serve, play once, stop): the plant itself is played."""
    import arc_pin.experiments.run_arm as run_arm
    import arc_pin.viz as viz
    from arc_pin.cli import main

    reports, served = [], {}
    run = run_arm.run

    def recording_run(*args, **kw):
        reports.append(run(*args, **kw))
        return reports[-1]

    def bounded_serve(results, **kw):
        served.update(kw, results=results)
        return serve_results(results, max_cycles=1, pause_s=0.0, **kw)

    monkeypatch.setattr(run_arm, "run", recording_run)
    monkeypatch.setattr(viz, "serve_results", bounded_serve)
    robot = str(erd_urdf("ur5")) if spec.endswith("path") else spec
    code = main(["run", "--robot", robot, "--t-final", "0.05", "--view", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0, out
    (report,) = reports
    plant = served["robot"]
    assert plant is report.robot  # the Robot object simulated, not one reloaded by name
    assert plant.payload is not None and plant.payload.mass == pytest.approx(report.data["payload_true"])
    (res,) = served["results"].values()
    assert np.asarray(res.q).shape[1] == plant.model.nq
    assert out.count("arc-pin: playing DCARC") == 1 and "skipping" not in out
    assert "http://127.0.0.1:" in out
    assert probe.servers() == []
