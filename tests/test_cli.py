"""The ``singid`` command line."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import singid
from singid.cli import main, sample_configuration


def test_default_is_the_summary_of_the_paper_robot(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "Robot 'paper': 6 joints (PRRRRR)" in out
    assert "d1" in out
    assert "prismatic" in out
    assert "Tool pose T = fk(q)" in out
    assert "Jacobian J(q), frame 'base'" in out
    assert main(["summary"]) == 0
    assert capsys.readouterr().out == out


def test_summary_options(capsys, tmp_path):
    assert main(["--robot", "panda", "--frame", "tool", "--precision", "2"]) == 0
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
    assert main(["--urdf", str(urdf)]) == 0
    assert "Robot 'arm': 1 joints (R)" in capsys.readouterr().out


def test_sample_configuration_is_inside_the_limits():
    for name in singid.catalog_names():
        robot = singid.Robot.catalog(name)
        q = sample_configuration(robot)
        assert np.all((robot.limits[:, 0] <= q) & (q <= robot.limits[:, 1]))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--robot", "r2d2"], "unknown catalog robot 'r2d2'"),
        (["--q", "1,2"], "q has shape (2,), expected (6,)"),
        (["--q", "nan 0 0 0 0 0"], "q must be finite"),
        (["--param", "b=1"], "invalid b"),
        (["--urdf", "/nonexistent/arm.urdf"], "cannot read"),
        (["--tip", "x"], "--base and --tip apply to --urdf only"),
    ],
)
def test_bad_input_is_a_message_and_status_2(capsys, argv, message):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("singid: error: ")
    assert message in captured.err
    assert "Traceback" not in captured.err


@pytest.mark.parametrize("argv", [["--q", "abc"], ["--param", "a2"], ["frobnicate"]])
def test_bad_arguments_are_usage_errors(capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "usage: singid" in capsys.readouterr().err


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
