"""The ``singid`` command line."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import singid
from singid import cli, scenarios
from singid.cli import main, sample_configuration

# A generic UR5 configuration: joint3 is set by each trajectory.
UR5_BASE = np.array([0.4, -1.1, 0.5, 0.7, 1.2, 0.3])


def run_json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def classes_by_joints(document: dict) -> dict[tuple[int, ...], str]:
    return {tuple(f["joints"]): f["class"] for f in document["families"]}


def write_trajectory(path: Path, joint: int, start: float, stop: float, count: int = 41) -> Path:
    q = np.tile(UR5_BASE, (count, 1))
    q[:, joint] = np.linspace(start, stop, count)
    np.savetxt(path, q, delimiter=",")
    return path


# --- summary ---------------------------------------------------------------------------------


def test_summary_of_the_paper_robot(capsys):
    assert main(["summary"]) == 0
    out = capsys.readouterr().out
    assert "Robot 'paper': 6 joints (PRRRRR)" in out
    assert "d1" in out
    assert "prismatic" in out
    assert "Tool pose T = fk(q)" in out
    assert "Jacobian J(q), frame 'base'" in out


def test_summary_options(capsys, tmp_path):
    assert main(["summary", "--robot", "panda", "--frame", "tool", "--precision", "2"]) == 0
    out = capsys.readouterr().out
    assert "Robot 'panda': 7 joints" in out
    assert "frame 'tool'" in out
    assert main(["summary", "--robot", "paper", "--param", "a2=0.3", "--q", "0 0 0 0 0 0"]) == 0
    out = capsys.readouterr().out
    assert "q = [0.0000, 0.0000" in out
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        '<robot name="arm"><link name="a"/><link name="b"/>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )
    assert main(["summary", "--urdf", str(urdf)]) == 0
    assert "Robot 'arm': 1 joints (R)" in capsys.readouterr().out


def test_sample_configuration_is_inside_the_limits():
    for name in singid.catalog_names():
        robot = singid.Robot.catalog(name)
        q = sample_configuration(robot)
        assert np.all((robot.limits[:, 0] <= q) & (q <= robot.limits[:, 1]))


# --- report ----------------------------------------------------------------------------------


def test_default_is_the_report_of_the_paper_robot(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "Robot 'paper': 6 joints (PRRRRR" in out
    assert "1. theta3 = -π/2 or π/2" in out
    assert "2. theta5 = 0 or π" in out
    assert "fold: the tool can leave only toward f" in out
    assert "self-motion: the tool cannot move along ±u with the regular rows held" in out
    assert "two-sided" not in out
    # Stretched (θ₃ = π/2) the wrist centre can only move inward, folded only outward.
    stretched = out[out.index("theta3 = π/2:") :]
    folded = out[out.index("theta3 = -π/2:") : out.index("theta3 = π/2:")]
    assert "moves the wrist centre toward the axis of theta2 (inward)" in stretched
    assert "moves the wrist centre away from the axis of theta2 (outward)" in folded
    assert "escape toward f, order 2" in out
    assert "escape toward +u or -u after a reconfiguration along the self-motion" in out
    assert "tracks +u or -u at unit speed, every task row exact" in out
    assert "order 3" not in out
    assert main(["report"]) == 0
    assert capsys.readouterr().out == out


def test_report_json_of_the_ur5(capsys):
    document = run_json(capsys, ["report", "--robot", "ur5", "--samples", "100"])
    assert document["schema"] == "singid-report/3"
    assert document["robot"]["name"] == "ur5"
    assert document["task"]["row_names"] == ["vx", "vy", "vz", "wx", "wy", "wz"]
    assert classes_by_joints(document) == {
        (2,): "fold",  # elbow, s3 = 0
        (4,): "self_motion",  # wrist, s5 = 0
        (1, 2, 3): "fold",  # shoulder, a2 c2 + a3 c23 + d5 s234 = 0
    }
    for family in document["families"]:
        for key in (
            "condition",
            "joints",
            "values",
            "class",
            "corank",
            "representative",
            "sigma_min",
            "A",
            "A_unit",
            "feasible_direction",
            "escape",
            "cone",
            "self_motion_tangent",
        ):
            assert key in family
        assert "verdicts" not in family
        assert family["cone"] is None
        assert family["corank"] == 1
        assert family["sigma_min"] < 1e-9
        assert set(family["escape"]) >= {"qdot", "qddot", "qdddot", "order", "reconfiguration"}
        robot = singid.Robot.catalog("ur5")
        q = np.array(family["representative"])
        if family["class"] == "fold":
            f = np.array(family["feasible_direction"])
            np.testing.assert_allclose(f, robot.analyze(q).feasible_direction, atol=1e-12)
            assert family["escape"]["order"] == 2
            assert family["side"] in ("+u", "-u")
            assert family["A_unit"] * (1 if family["side"] == "+u" else -1) > 0
            # The escape motion leaves along f: d'' = qdot^T Theta qdot has the sign of A.
            qdot = np.array(family["escape"]["qdot"])
            assert np.linalg.norm(robot.jacobian(q) @ qdot) < 1e-9
            assert family["escape"]["reconfiguration"] is None
        else:
            # The wrist: a self-motion. Both sides after a reconfiguration with the tool at rest.
            assert family["feasible_direction"] is None
            assert family["self_motion_tangent"] is not None
            assert [e["side"] for e in family["escapes"]] == ["+u", "-u"]
            u = np.array(family["u"])
            for escape, sign in zip(family["escapes"], (1.0, -1.0)):
                assert escape["feasibility"] == "after_reconfiguration"
                assert escape["order"] == 1
                moved = escape["reconfiguration"]
                assert moved["arc_length"] > 0.1
                q_end = np.array(moved["q"])
                # The representative is on the singular set to Newton's accuracy (1e-12), not
                # exactly on the self-motion.
                assert moved["pose_drift"] < 1e-10
                np.testing.assert_allclose(robot.fk(q_end), robot.fk(q), rtol=0, atol=1e-10)
                np.testing.assert_allclose(
                    robot.jacobian(q_end) @ np.array(moved["qdot_after"]), sign * u, atol=1e-12
                )
    elbow = next(f for f in document["families"] if f["joints"] == [2])
    assert elbow["condition"] == "joint3 = 0 or π"
    stretched, folded = elbow["branches"]
    assert stretched["value"] == pytest.approx(0.0, abs=1e-9)
    assert folded["value"] == pytest.approx(np.pi)
    assert "toward the axis of joint2 (inward)" in stretched["reading"]


def test_report_json_of_the_puma_560(capsys):
    document = run_json(capsys, ["report", "--robot", "puma560", "--samples", "100"])
    assert classes_by_joints(document) == {
        (2,): "fold",  # elbow, a3 s3 + d4 c3 = 0
        (4,): "self_motion",  # wrist, s5 = 0
        (1, 2): "fold",  # shoulder, a2 c2 + a3 c23 - d4 s23 = 0
    }
    elbow = next(f for f in document["families"] if f["joints"] == [2])
    a3, d4 = 0.0203, 0.4318
    for value in elbow["values"]:
        assert a3 * np.sin(value) + d4 * np.cos(value) == pytest.approx(0.0, abs=1e-9)


def test_report_json_of_the_paper_robot(capsys):
    document = run_json(capsys, ["--samples", "100"])
    assert document["robot"]["name"] == "paper"
    assert classes_by_joints(document) == {(2,): "fold", (4,): "self_motion"}
    arm = next(f for f in document["families"] if f["joints"] == [2])
    np.testing.assert_allclose(arm["values"], [-np.pi / 2, np.pi / 2], atol=1e-9)
    assert [b["class"] for b in arm["branches"]] == ["fold", "fold"]
    wrist = next(f for f in document["families"] if f["joints"] == [4])
    # THEORY.md §8: c does not vanish, but the fibre's cubic coefficient kappa does.
    assert wrist["two_sided_cause"] is None
    assert wrist["third_order"]["c_norm"] > 1e-3
    assert abs(wrist["third_order"]["kappa"]) <= wrist["zero_tolerance"]
    assert {e["feasibility"] for e in wrist["escapes"]} == {"after_reconfiguration"}


def test_report_of_one_configuration(capsys):
    q = [0.4, -1.1, 0.0, 0.7, 1.2, 0.3]
    text = ",".join(map(str, q))
    assert main(["report", "--robot", "ur5", "--q", text]) == 0
    out = capsys.readouterr().out
    assert "fold: the tool can leave only toward f" in out
    assert "rank 5 of 6" in out
    assert "singular values" in out
    assert "escape toward f, order 2" in out
    document = run_json(capsys, ["report", "--robot", "ur5", "--q", text])
    entry = document["configuration"]
    analysis = singid.Robot.catalog("ur5").analyze(q)
    assert entry["class"] == "fold"
    assert entry["rank"] == 5
    assert entry["A"] == pytest.approx(analysis.A)
    assert entry["A_unit"] == pytest.approx(analysis.A_unit)
    np.testing.assert_allclose(entry["singular_values"], analysis.singular_values)
    regular = run_json(capsys, ["report", "--robot", "ur5", "--q", "0.4,-1.1,0.5,0.7,1.2,0.3"])
    assert regular["configuration"]["class"] == "regular"
    assert regular["configuration"]["escape"] is None
    assert regular["configuration"]["A"] is None
    near = run_json(capsys, ["report", "--robot", "ur5", "--q", "0.4,-1.1,0.005,0.7,1.2,0.3"])
    assert near["configuration"]["class"] == "near_singular"


def test_report_of_the_ur5_lists_its_wrist_self_motion(capsys):
    assert main(["report", "--robot", "ur5", "--samples", "100"]) == 0
    out = capsys.readouterr().out
    wrist = out[out.index("joint5 = 0 or π") :]
    assert "self-motion: the tool cannot move along ±u with the regular rows held" in wrist
    assert "joint5 = 0: self_motion, rank 5 of 6" in wrist
    assert "escape toward +u or -u after a reconfiguration along the self-motion" in wrist
    assert "joint travel = [" in wrist
    assert "arc length" in wrist


def test_report_of_the_upright_ur5_shows_the_cone(capsys):
    upright = "0,-1.5707963267948966,0,-1.5707963267948966,0,0"
    assert main(["report", "--robot", "ur5", "--q", upright]) == 0
    out = capsys.readouterr().out
    assert "higher_corank, rank 3 of 6" in out
    assert "strictly inside the half-space axis·y > 0 (margin 0.03" in out
    assert "% of the lost directions" in out
    assert "arbitrary: any rotation of it is an equally valid SVD" in out
    assert "only the cone is a property of the robot" in out
    for k in (1, 2, 3):
        assert f"+u{k} " in out
    document = run_json(capsys, ["report", "--robot", "ur5", "--q", upright])
    entry = document["configuration"]
    assert "verdicts" not in entry
    cone = entry["cone"]
    analysis = singid.Robot.catalog("ur5").analyze([0, -np.pi / 2, 0, -np.pi / 2, 0, 0])
    assert analysis.cone is not None
    margin, axis = analysis.cone.half_space()
    assert cone["margin"] == pytest.approx(margin)
    assert margin > 0
    assert cone["in_half_space"] is True
    np.testing.assert_allclose(cone["axis"], axis, atol=1e-12)
    assert cone["coverage"] == pytest.approx(analysis.cone.coverage())
    assert cone["degenerate"] is False
    assert len(cone["basis"]) == 3
    for k, sides in enumerate(cone["basis"]):
        np.testing.assert_allclose(sides["u"], analysis.cone.lost_directions[:, k], atol=1e-12)
        for key, sign in (("plus", 1.0), ("minus", -1.0)):
            where, _ = analysis.cone.reach(sign * analysis.cone.lost_directions[:, k])
            assert sides[key] == where
            assert (sides[f"{key}_null_rate"] is None) == (where != "inside")
    assert entry["escape"] is None


def test_report_task_and_threshold_options(capsys):
    document = run_json(
        capsys,
        ["report", "--robot", "ur5", "--samples", "40", "--task", "position"],
    )
    assert document["task"]["rows"] == [0, 1, 2]
    assert document["families"]
    near = run_json(
        capsys,
        ["report", "--robot", "ur5", "--q", "0.4,-1.1,0.05,0.7,1.2,0.3", "--threshold", "0.5"],
    )
    assert near["configuration"]["class"] == "near_singular"


UR5_DH = """\
# the UR5, standard DH, angles in degrees
# angles: degrees
type, a, alpha, d, theta, name, lower, upper
R, 0, 90, 0.089159, 0, shoulder_pan, -360, 360
R, -0.425, 0, 0, 0, shoulder_lift, -360, 360
R, -0.39225, 0, 0, 0, elbow, -360, 360
R, 0, 90, 0.10915, 0, wrist1, -360, 360
R, 0, -90, 0.09465, 0, wrist2, -360, 360
R, 0, 0, 0.0823, 0, wrist3, -, -
"""


def test_a_dh_file_gives_the_catalog_robot(capsys, tmp_path):
    path = tmp_path / "ur5.dh"
    path.write_text(UR5_DH)
    robot = cli.load_dh(str(path))
    assert robot.name == "ur5"
    assert robot.joint_names[2] == "elbow"
    np.testing.assert_allclose(robot.limits[0], [-2 * np.pi, 2 * np.pi])
    assert np.all(np.isinf(robot.limits[5]))
    catalog = singid.Robot.catalog("ur5")
    q = UR5_BASE
    np.testing.assert_allclose(robot.fk(q), catalog.fk(q), atol=1e-12)
    document = run_json(capsys, ["report", "--dh", str(path), "--samples", "100"])
    assert classes_by_joints(document) == {(2,): "fold", (4,): "self_motion", (1, 2, 3): "fold"}
    # Whitespace-separated, modified convention.
    spaced = tmp_path / "two.txt"
    spaced.write_text("# convention: modified\ntype a alpha d theta\nR 0 0 0 0\nR 1 0 0 0\n")
    planar = cli.load_dh(str(spaced))
    assert planar.dof == 2
    assert planar.fk([0.0, 0.0])[0, 3] == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("type, a, alpha, d\nR, 0, 0, 0\n", "the header lacks column(s) theta"),
        ("type, a, alpha, d, theta, colour\nR, 0, 0, 0, 0, red\n", "unknown column 'colour'"),
        ("type, a, alpha, d, theta\nR, 0, 0, 0\n", "line 2: expected 5 fields"),
        ("type, a, alpha, d, theta\nR, 0, x, 0, 0\n", "line 2, column alpha: 'x' is not a number"),
        ("type, a, alpha, d, theta\nQ, 0, 0, 0, 0\n", "type 'Q' is not R or P"),
        ("# convention: craig2\ntype, a, alpha, d, theta\nR, 0, 0, 0, 0\n", "convention"),
        ("type, a, alpha, d, theta\n", "no DH rows"),
    ],
)
def test_bad_dh_files(capsys, tmp_path, text, message):
    path = tmp_path / "bad.dh"
    path.write_text(text)
    assert main(["report", "--dh", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("singid: error: ")
    assert message in err


def test_no_progress_bar_when_stderr_is_not_a_terminal():
    result = subprocess.run(
        [sys.executable, "-m", "singid", "report", "--robot", "ur5", "--samples", "50"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "1. f(joint2, joint3, joint4) = 0" in result.stdout
    assert result.stderr == ""


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal(capsys, monkeypatch):
    terminal = FakeTerminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    assert main(["report", "--robot", "ur5", "--samples", "50"]) == 0
    drawn = terminal.getvalue()
    assert "singid: searching [" in drawn
    assert "50/50" in drawn
    assert drawn.endswith("\r")  # erased at the end
    assert "searching" not in capsys.readouterr().out


# --- check-trajectory ------------------------------------------------------------------------


def test_a_trajectory_through_the_stretched_elbow_is_infeasible(capsys, tmp_path):
    path = write_trajectory(tmp_path / "through.csv", 2, -0.3, 0.3)
    assert main(["check-trajectory", str(path), "--robot", "ur5"]) == 1
    out = capsys.readouterr().out
    assert "crossing at" in out
    assert "fold, INFEASIBLE" in out
    assert "exit status 1" in out
    document = json.loads(_json_of(capsys, ["check-trajectory", str(path), "--robot", "ur5"], 1))
    (event,) = [e for e in document["events"] if e["kind"] != "near_approach"]
    assert event["class"] == "fold"
    assert event["verdict"] == "infeasible"
    assert event["q"][2] == pytest.approx(0.0, abs=1e-9)
    assert document["infeasible"] == 1
    assert document["exit_status"] == 1
    # The documented rule, from the binding directly: with the trajectory's regular task rates
    # the quadratic A qs^2 + B qs + C = 0 (d'' = 0, passing through) has no real root.
    robot = singid.Robot.catalog("ur5")
    qstar = np.array(event["q"])
    analysis = robot.analyze(qstar)
    qdot = np.zeros(6)
    qdot[2] = 0.6 / 40
    ydot = analysis.K @ qdot
    np.testing.assert_allclose(event["ydot"], ydot, atol=1e-12)
    assert not robot.feasible_acceleration(qstar, ydot, 0.0).feasible
    # What the trajectory itself does there: it turns back toward f (d'' of the sign of A).
    assert event["trajectory_dddot"] * analysis.A > 0


def _json_of(capsys: pytest.CaptureFixture[str], argv: list[str], status: int) -> str:
    assert main([*argv, "--json"]) == status
    return capsys.readouterr().out


def test_a_trajectory_that_avoids_the_elbow_passes(capsys, tmp_path):
    path = write_trajectory(tmp_path / "avoid.csv", 2, 0.3, 1.0)
    assert main(["check-trajectory", str(path), "--robot", "ur5"]) == 0
    out = capsys.readouterr().out
    assert "0 crossing(s)" in out
    assert "exit status 0" in out


def test_crossings_that_can_be_passed(capsys, tmp_path):
    # The folded elbow (θ₃ = π) bounds the reachable region from inside: a tool path tangent
    # to it stays reachable, so the quadratic has a root.
    folded = write_trajectory(tmp_path / "folded.csv", 2, np.pi - 0.2, np.pi + 0.2, count=40)
    document = json.loads(_json_of(capsys, ["check-trajectory", str(folded), "--robot", "ur5"], 0))
    elbow = [e for e in document["events"] if abs(e["q"][2] - np.pi) < 1e-6]
    assert len(elbow) == 1
    assert elbow[0]["kind"] == "crossing"
    assert elbow[0]["class"] == "fold"
    assert elbow[0]["verdict"] == "feasible"
    assert len(elbow[0]["roots"]) == 2


def test_a_wrist_crossing_is_undecided(capsys, tmp_path):
    # The wrist (θ₅ = 0) is a self-motion: no side of u with the regular rows held, so a
    # task-space controller cannot follow ±u there without reconfiguring; it does not fail.
    wrist = write_trajectory(tmp_path / "wrist.csv", 4, -0.3, 0.25, count=30)
    document = json.loads(_json_of(capsys, ["check-trajectory", str(wrist), "--robot", "ur5"], 0))
    (event,) = [e for e in document["events"] if e["kind"] != "near_approach"]
    assert event["kind"] == "crossing"
    assert event["class"] == "self_motion"
    assert event["verdict"] == "undecided"
    assert "task-space controller cannot follow ±u" in event["reason"]
    assert "reconfiguring along the self-motion" in event["reason"]
    assert 0 < event["index"] < 29
    assert document["infeasible"] == 0
    assert main(["check-trajectory", str(wrist), "--robot", "ur5"]) == 0
    out = capsys.readouterr().out
    assert "self_motion, UNDECIDED" in out


def test_near_approaches_are_reported_but_do_not_fail(capsys, tmp_path):
    # θ₃ down to 0.004 rad from the stretched elbow and back: close, but not through.
    q = np.tile(UR5_BASE, (29, 1))
    q[:, 2] = np.concatenate([np.linspace(0.3, 0.004, 15), np.linspace(0.004, 0.3, 15)[1:]])
    path = tmp_path / "near.csv"
    np.savetxt(path, q, delimiter=",")
    document = json.loads(_json_of(capsys, ["check-trajectory", str(path), "--robot", "ur5"], 0))
    (event,) = document["events"]
    assert event["kind"] == "near_approach"
    assert event["class"] == "near_singular"
    assert event["index"] == 14
    assert 1e-4 < event["sigma_ratio"] < 1e-2
    assert document["crossings"] == 0


def test_time_column_and_npy_input(capsys, tmp_path):
    q = np.tile(UR5_BASE, (21, 1))
    q[:, 2] = np.linspace(-0.25, 0.35, 21)
    t = np.linspace(0.0, 4.0, 21)
    table = np.column_stack([t, q])
    csv = tmp_path / "timed.csv"
    np.savetxt(csv, table, delimiter=",", header="time,j1,j2,j3,j4,j5,j6", comments="")
    document = json.loads(_json_of(capsys, ["check-trajectory", str(csv), "--robot", "ur5"], 1))
    assert document["time_column"] is True
    (event,) = [e for e in document["events"] if e["kind"] == "crossing"]
    # θ₃ = 0 at a fifth of the way from -0.25 to 0.35... at 0.25/0.6 of 4 s.
    assert event["time"] == pytest.approx(4.0 * 0.25 / 0.6, abs=1e-6)
    npy = tmp_path / "timed.npy"
    np.save(npy, table)
    assert main(["check-trajectory", str(npy), "--robot", "ur5", "--time-column"]) == 1
    np.save(npy, q)
    assert main(["check-trajectory", str(npy), "--robot", "ur5"]) == 1
    capsys.readouterr()


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("0,0,0,0,0,0\n0,0,abc,0,0,0\n", "line 2, column 3: 'abc' is not a number"),
        ("0,0,0,0,0,0\n0,0,0,0,0\n", "line 2: expected 6 values like the first row, got 5"),
        ("0,0,0,0,0\n0,0,0,0,0\n", "has 5 columns, expected 6 (one per joint of 'ur5')"),
        (
            "0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n",
            "has 7 columns, expected 6 (one per joint of 'ur5'); if the first column is time",
        ),
        ("t,a,b\n0,1,2\n1,2,3\n", "has 3 columns, expected 7: the time, then one per joint"),
        ("0,0,0,0,0,0\n", "at least 2 samples"),
        ("# nothing\n", "no samples"),
        ("t,1,2,3,4,5,6\n1,0,0,0,0,0,0\n0,0,0,0,0,0,0\n", "must increase strictly"),
        ("0,0,0,0,0,0\n0,0,nan,0,0,0\n", "sample 1, column 3 is not finite"),
    ],
)
def test_bad_trajectories_are_a_message_and_status_2(capsys, tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    assert main(["check-trajectory", str(path), "--robot", "ur5"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("singid: error: ")
    assert message in captured.err
    assert "Traceback" not in captured.err


def test_bad_trajectory_files_from_the_shell(tmp_path):
    missing = tmp_path / "missing.csv"
    malformed = tmp_path / "malformed.csv"
    malformed.write_text("0,0,0,0,0,0\n0,0,0,x,0,0\n")
    npy = tmp_path / "bad.npy"
    npy.write_bytes(b"not an array")
    for path, message in [
        (missing, "no such file"),
        (malformed, "'x' is not a number"),
        (npy, "cannot read trajectory"),
    ]:
        result = subprocess.run(
            [sys.executable, "-m", "singid", "check-trajectory", str(path), "--robot", "ur5"],
            capture_output=True,
            text=True,
            check=False,
        )
        assert result.returncode == 2
        assert "Traceback" not in result.stderr
        assert result.stderr.startswith("singid: error: ")
        assert message in result.stderr


def test_check_trajectory_requires_a_robot(capsys, tmp_path):
    # A gate must not guess: without a robot any 6-column file used to pass as the paper's.
    path = write_trajectory(tmp_path / "through.csv", 2, -0.3, 0.3)
    assert main(["check-trajectory", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("singid: error: check-trajectory needs the robot")
    assert "--robot NAME, --urdf FILE or --dh FILE" in captured.err


def test_two_samples_across_the_elbow_and_the_wrist_fail_the_gate(capsys, tmp_path):
    # det J has the same sign at both samples (it changes sign twice between them): the search
    # between samples finds theta3 = 0 at s = 3/8 and theta5 = 0 at s = 3/4.
    q = np.tile(UR5_BASE, (2, 1))
    q[:, 2] = (-0.3, 0.5)
    q[:, 4] = (-0.6, 0.2)
    path = tmp_path / "jump.csv"
    np.savetxt(path, q, delimiter=",")
    argv = ["check-trajectory", str(path), "--robot", "ur5"]
    document = json.loads(_json_of(capsys, argv, 1))
    assert document["schema"] == "singid-check-trajectory/2"
    assert document["crossings"] == 2
    elbow, wrist = document["events"]
    assert elbow["index"] == pytest.approx(0.375, abs=1e-12)
    assert elbow["q"][2] == pytest.approx(0.0, abs=1e-12)
    assert (elbow["class"], elbow["verdict"]) == ("fold", "infeasible")
    assert wrist["index"] == pytest.approx(0.75, abs=1e-12)
    assert wrist["q"][4] == pytest.approx(0.0, abs=1e-12)
    assert (wrist["class"], wrist["verdict"]) == ("self_motion", "undecided")
    assert document["longest_segment"] == pytest.approx(np.linalg.norm(q[1] - q[0]))
    assert document["unresolved"] == []
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "searched between samples to a joint step of 0.001" in out
    assert "2 crossing(s) or touch(es), 1 infeasible" in out


def test_an_unresolved_segment_fails_the_gate(capsys, tmp_path):
    q = np.tile(UR5_BASE, (2, 1))
    q[:, 2] = (0.3, 1.0)
    path = tmp_path / "coarse.csv"
    np.savetxt(path, q, delimiter=",")
    argv = ["check-trajectory", str(path), "--robot", "ur5", "--max-pieces", "1"]
    document = json.loads(_json_of(capsys, argv, 1))
    (segment,) = document["unresolved"]
    assert segment["samples"] == [0, 1]
    assert document["infeasible"] == 0
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "not searched to the resolution" in out
    assert "1 segment(s) unresolved -> exit status 1" in out
    # With the default budget the same segment is searched and passes.
    assert main(["check-trajectory", str(path), "--robot", "ur5"]) == 0
    capsys.readouterr()


def test_a_feasible_fold_escape_is_predicted_along_its_direction(capsys):
    document = run_json(capsys, ["report", "--robot", "ur5", "--q", "0.3,-1,0,0.4,1.1,0.2"])
    escape = document["configuration"]["escape"]
    assert escape["feasibility"] == "feasible"
    assert escape["predicted"] == pytest.approx(1.0, rel=1e-12)


# --- servo -----------------------------------------------------------------------------------


UR5_ELBOW = [0.3, -1.0, 0.0, 0.4, 1.1, 0.2]


def test_servo_compares_the_resolvers(capsys, tmp_path):
    robot = singid.Robot.catalog("ur5")
    f = robot.analyze(UR5_ELBOW).feasible_direction
    twist = ",".join(f"{v:.17g}" for v in 0.05 * f)
    argv = ["servo", "--robot", "ur5", "--q", ",".join(map(str, UR5_ELBOW)), "--twist", twist]
    document = run_json(capsys, [*argv, "--duration", "1"])
    assert document["schema"] == "singid-servo/1"
    assert document["class"] == "fold"
    by_name = {r["name"]: r for r in document["resolvers"]}
    assert list(by_name) == ["singid", "pinv", "dls", "adaptive dls", "moveit rule"]
    # THEORY.md §11: at the fold the first-order resolvers do not move the tool toward f;
    # singid's servo does (the target: 1 cm within 0.5 s).
    assert by_name["singid"]["to_1cm"] is not None
    assert by_name["singid"]["to_1cm"] <= 0.5
    for name in ("pinv", "dls", "adaptive dls", "moveit rule"):
        assert by_name[name]["to_1cm"] is None, name
        assert abs(by_name[name]["fraction"]) < 0.01, name
    # The same numbers as the package's scenario code, run directly.
    runs = scenarios.run(robot, UR5_ELBOW, 0.05 * f, 1.0)
    assert by_name["singid"]["fraction"] == pytest.approx(runs[0][1].fraction, rel=1e-12)
    plot = tmp_path / "servo.png"
    assert main([*argv, "--duration", "0.2", "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    assert "| scenario | resolver | 1 cm after |" in out
    for name in by_name:
        assert f"| command | {name} |" in out
    assert f"wrote {plot}" in out
    assert plot.stat().st_size > 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--q", "0,0,0,0,0,0", "--twist", "0,0,1,0,0,0"], "servo needs a robot"),
        (["--robot", "ur5", "--q", "0,0,0,0,0,0", "--twist", "0,0,1"], "--twist has 3 value(s)"),
        (["--robot", "ur5", "--q", "0,0,0", "--twist", "0,0,1,0,0,0"], "--q has 3 value(s)"),
        (["--robot", "ur5", "--q", "0,0,0,0,0,0", "--twist", "0,0,0,0,0,0"], "not zero"),
    ],
)
def test_bad_servo_input_is_a_message_and_status_2(capsys, argv, message):
    assert main(["servo", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("singid: error: ")
    assert message in captured.err


# --- map -------------------------------------------------------------------------------------


def test_the_map_shows_the_singular_curves(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib.image

    out = tmp_path / "map.png"
    argv = ["map", "--robot", "ur5", "--joints", "2,3", "--out", str(out), "--resolution", "50"]
    assert main(argv) == 0
    assert "fold" in capsys.readouterr().out
    pixels = matplotlib.image.imread(str(out))[:, :, :3]
    assert pixels.shape[0] > 200
    assert pixels.shape[1] > 200
    fold = np.array([0xD6, 0x27, 0x28]) / 255.0
    red = np.all(np.abs(pixels - fold) < 0.08, axis=2)
    assert red.sum() > 500, red.sum()
    # The grey scale of sigma_min: both dark (near singular) and light regions appear.
    grey = (np.abs(pixels[:, :, 0] - pixels[:, :, 1]) < 0.01) & (
        np.abs(pixels[:, :, 1] - pixels[:, :, 2]) < 0.01
    )
    levels = pixels[:, :, 0][grey]
    assert (levels < 0.2).sum() > 500
    assert ((levels > 0.6) & (levels < 0.99)).sum() > 500


def test_the_map_of_a_paper_slice_has_both_classes(capsys, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    import matplotlib.image
    import matplotlib.pyplot as plt

    # Keep the figure to read its legend.
    figures = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: figures.append(fig))
    out = tmp_path / "paper.png"
    argv = ["map", "--joints", "3,5", "--out", str(out), "--resolution", "40"]
    assert main(argv) == 0
    report = capsys.readouterr().out
    assert "fold" in report
    assert "self_motion" in report
    (figure,) = figures
    labels = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
    close(figure)
    assert "fold" in labels
    assert "self_motion" in labels
    assert cli.CLASS_COLOURS["self_motion"] not in {
        colour for name, colour in cli.CLASS_COLOURS.items() if name != "self_motion"
    }
    pixels = matplotlib.image.imread(str(out))[:, :, :3]
    green = np.all(np.abs(pixels - np.array([0x2C, 0xA0, 0x2C]) / 255.0) < 0.08, axis=2)
    assert green.sum() > 300


def test_map_without_matplotlib(capsys, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    out = tmp_path / "map.png"
    assert main(["map", "--robot", "ur5", "--joints", "2,3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "pip install 'singid[plot]'" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--joints", "2,2"], "--joints must name two different joints numbered 1 to 6"),
        (["--joints", "0,3"], "numbered 1 to 6, got '0,3'"),
        (["--joints", "2,3", "--q", "1,2"], "--q has 2 value(s), expected 6"),
    ],
)
def test_bad_map_arguments(capsys, tmp_path, argv, message):
    pytest.importorskip("matplotlib")
    assert main(["map", "--robot", "ur5", "--out", str(tmp_path / "m.png"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("singid: error: ")
    assert message in err


# --- errors and entry points -----------------------------------------------------------------


@pytest.mark.parametrize("command", [[], ["summary"], ["report"]])
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--robot", "r2d2"], "--robot r2d2: unknown catalog robot 'r2d2'"),
        (["--q", "1,2"], "--q has 2 value(s), expected 6 (one per joint of 'paper')"),
        (["--q", "nan 0 0 0 0 0"], "--q must be finite, but entry 1 is nan"),
        (["--q", "[0, 0, 0, 0, 0, inf]"], "--q must be finite, but entry 6 is inf"),
        (["--param", "b=1"], "--param b=1: invalid b"),
        (["--urdf", "/nonexistent/arm.urdf"], "--urdf /nonexistent/arm.urdf: "),
        (["--dh", "/nonexistent/arm.dh"], "cannot read DH file /nonexistent/arm.dh"),
        (["--tip", "x"], "--base and --tip apply to --urdf only"),
    ],
)
def test_bad_input_is_a_message_and_status_2(capsys, command, argv, message):
    assert main([*command, *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("singid: error: ")
    assert message in captured.err
    assert "Traceback" not in captured.err


@pytest.mark.parametrize(
    "argv",
    [
        ["--q", "abc"],
        ["--param", "a2"],
        ["frobnicate"],
        ["--samples", "0"],
        ["--robot", "ur5", "--urdf", "x.urdf"],
        ["summary", "--frame", "nowhere"],
        ["map", "--robot", "ur5"],
        ["check-trajectory"],
    ],
)
def test_bad_arguments_are_usage_errors(capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "usage: singid" in capsys.readouterr().err


def test_help_documents_the_formats(capsys):
    for command, phrases in [
        (
            "report",
            [
                'schema "singid-report/3"',
                "DH table files",
                "# convention:",
                "self_motion: A = 0, kappa = 0",
                "only the cone is a property of the robot",
            ],
        ),
        ("map", ["numbered from 1", "det J", "qdot = N qs_dot", "self-motion green"]),
        (
            "check-trajectory",
            [
                "INFEASIBLE when it has none",
                "d'' = 0",
                "Exit status 0",
                "Self-motion crossings",
                "a task-space controller cannot follow +u or -u",
                'schema "singid-check-trajectory/2"',
                "crossings between coarse samples are found",
                "FAILS the check",
            ],
        ),
        ("servo", ["singid-servo/1", "along/commanded", "MoveIt"]),
    ]:
        with pytest.raises(SystemExit) as info:
            main([command, "--help"])
        assert info.value.code == 0
        text = capsys.readouterr().out
        for phrase in phrases:
            assert phrase in " ".join(text.split()), (command, phrase)


def test_module_entry_point():
    result = subprocess.run(
        [sys.executable, "-m", "singid", "--robot", "nope"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "unknown catalog robot" in result.stderr
    version = subprocess.run(
        [sys.executable, "-m", "singid", "--version"], capture_output=True, text=True, check=True
    )
    assert version.stdout.strip() == f"singid {singid.__version__}"
    report = subprocess.run(
        [sys.executable, "-m", "singid", "--samples", "40"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "Robot 'paper'" in report.stdout
    assert "theta3 = -π/2 or π/2" in report.stdout


# --- vectors and flags in messages -----------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["--q", "-1.57,0,0,0,0,0"],
        ["--q", "-1.57 0 0 0 0 0"],
        ["--q", "[-1.57, 0, 0, 0, 0, 0]"],
        ["--q=-1.57,0,0,0,0,0"],
        ["--q", "[ -1.57 0 0 0 0 0 ]"],
    ],
)
@pytest.mark.parametrize("command", ["report", "summary"])
def test_vectors_may_start_negative_and_be_bracketed(capsys, command, argv):
    assert main([command, "--robot", "ur5", *argv]) == 0
    out = capsys.readouterr().out
    assert ("joint1 -1.5700" if command == "report" else "q = [-1.5700, 0.0000") in out


def test_report_with_a_negative_first_value_analyses_that_configuration(capsys):
    document = run_json(capsys, ["report", "--robot", "ur5", "--q", "-1.57,0,0,0,0,0"])
    q = document["configuration"]["q"]
    assert q == [-1.57, 0.0, 0.0, 0.0, 0.0, 0.0]
    analysis = singid.Robot.catalog("ur5").analyze(np.array(q))
    assert document["configuration"]["class"] == analysis.classification


def test_map_range_may_start_negative(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "m.png"
    argv = ["map", "--robot", "planar2r", "--joints", "1,2", "--out", str(out)]
    assert main([*argv, "--resolution", "20", "--range", "-1,1", "--q", "-0.5,0.5"]) == 0
    assert out.exists()
    assert main([*argv, "--range", "[-1, 1]", "--resolution", "20"]) == 0


@pytest.mark.parametrize("text", ["[]", "[1, 2", "1,,x", ""])
def test_bad_vectors_are_usage_errors(capsys, text):
    with pytest.raises(SystemExit) as info:
        main(["report", "--q", text])
    assert info.value.code == 2
    assert "argument --q: not a list of numbers" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--robot", "ur5", "--threshold", "1e-5"], "--threshold 1e-05: invalid"),
        (["--robot", "ur5", "--q", "0 0 0 0 0 0", "--threshold", "1e-5"], "--threshold 1e-05"),
        (["--robot", "planar2r", "--task", "full"], "--task full: invalid task"),
        (["--robot", "planar2r", "--q", "0.1 0.2", "--task", "full"], "--task full: invalid"),
    ],
)
def test_analysis_option_errors_name_the_flags(capsys, argv, message):
    assert main(["report", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert message in captured.err


def _two_leaf_urdf(path: Path) -> Path:
    path.write_text(
        '<robot name="fork"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint>'
        '<joint name="k" type="continuous"><parent link="a"/><child link="c"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )
    return path


@pytest.mark.parametrize(
    ("extra", "fragments"),
    [
        ([], ("the URDF has several leaves (b, c)", "choose one with --tip LINK")),
        (["--tip", "zz"], ("--tip zz (", "link 'zz' is not in the URDF")),
        (["--base", "zz", "--tip", "b"], ("--base zz (", "link 'zz' is not")),
        (["--base", "b", "--tip", "c"], ("--base b, --tip c (", "no kinematic path")),
    ],
)
def test_urdf_errors_name_the_flags(capsys, tmp_path, extra, fragments):
    urdf = _two_leaf_urdf(tmp_path / "fork.urdf")
    assert main(["summary", "--urdf", str(urdf), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("singid: error: ")
    for fragment in fragments:
        assert fragment in err
    assert "`tip`" not in err


def test_report_warns_about_a_configuration_outside_the_joint_limits(capsys):
    robot = singid.Robot.catalog("panda")
    q = [0.0, 0.0, 0.0, -1.0, 0.0, 2.0, 3.5]  # joint 7 stops at ±2.8973 rad
    assert main(["report", "--robot", "panda", "--q", ",".join(map(str, q))]) == 0
    captured = capsys.readouterr()
    assert "warning: outside the robot's joint limits: panda_joint7 = 3.5" in captured.out
    assert "singid: warning: --q is outside the robot's joint limits" in captured.err
    assert "manipulability" in captured.out
    document = run_json(capsys, ["report", "--robot", "panda", "--q", ",".join(map(str, q))])
    entry = document["configuration"]
    (violation,) = entry["limit_violations"]
    assert violation["joint"] == 6
    assert violation["name"] == "panda_joint7"
    assert violation["value"] == 3.5
    assert [violation["lower"], violation["upper"]] == list(robot.limits[6])
    analysis = robot.analyze(q)
    assert entry["manipulability"] == pytest.approx(analysis.manipulability)
    assert entry["condition_number"] == pytest.approx(analysis.condition_number)
    inside = run_json(capsys, ["report", "--robot", "panda", "--q", "0,0,0,-1,0,2,0.5"])
    assert inside["configuration"]["limit_violations"] == []
    assert "warning" not in capsys.readouterr().err


def test_check_trajectory_warns_about_samples_outside_the_joint_limits(capsys, tmp_path):
    robot = singid.Robot.catalog("panda")
    q = np.tile([0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.5], (21, 1))
    q[:, 6] = np.linspace(2.5, 3.3, 21)  # joint 7 stops at 2.8973 rad
    path = tmp_path / "past_the_stop.csv"
    np.savetxt(path, q, delimiter=",")
    status = main(["check-trajectory", str(path), "--robot", "panda"])
    captured = capsys.readouterr()
    assert "samples are outside the robot's joint limits" in captured.err
    assert "warning:" in captured.out
    document = json.loads(
        _json_of(capsys, ["check-trajectory", str(path), "--robot", "panda"], status)
    )
    expected = np.flatnonzero(q[:, 6] > robot.limits[6, 1])
    assert [entry["index"] for entry in document["outside_limits"]] == list(expected)
    assert {entry["name"] for entry in document["outside_limits"]} == {"panda_joint7"}
    assert f"{len(expected)} of 21 samples" in captured.err
    inside = write_trajectory(tmp_path / "avoid.csv", 2, 0.3, 1.0)
    document = json.loads(_json_of(capsys, ["check-trajectory", str(inside), "--robot", "ur5"], 0))
    assert document["outside_limits"] == []
