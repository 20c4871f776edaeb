"""The environments ./dev makes: the commands' (.venv) starts as plain Python does, with no
start-up hook; the ROS wheels, whose hook re-executes every process of their environment, live in
.venv-ros, which extends .venv (docs/ros.md). benchmarks/process_start.py times both."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
COMMANDS = ROOT / ".venv" / "bin" / "python"
ROS = ROOT / ".venv-ros" / "bin" / "python"
#: What the ROS wheels' hook sets, and its guard: a process started from one that went through
#: the hook inherits them (this test's own process may have).
HOOK_ENV = ("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "LD_LIBRARY_PATH")
pytestmark = pytest.mark.skipif(
    not COMMANDS.exists(), reason="tests ./dev's environments, and there is no .venv here"
)


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in HOOK_ENV}


def _started(python: Path, *argv: str) -> tuple[set[str], str | None, str]:
    """The modules a process imported, whether it went through the ROS hook, and its stdout."""
    probe = (
        "import os, sys; print(os.environ.get('_ROS_WHEELS_BOOTSTRAP_COMPLETE'), file=sys.stderr)"
    )
    run = subprocess.run(
        [str(python), "-X", "importtime", "-c", f"{probe}\n{' '.join(argv) or 'pass'}"],
        capture_output=True, text=True, env=_clean_env(), timeout=120, check=True,
    )  # fmt: skip
    lines = run.stderr.splitlines()
    modules = {line.rsplit("|", 1)[1].strip() for line in lines if line.startswith("import time:")}
    hooked = next(line for line in lines if not line.startswith("import time:"))
    return modules - {"imported package"}, None if hooked == "None" else hooked, run.stdout


def test_the_commands_environment_starts_without_any_hook() -> None:
    modules, hooked, _ = _started(COMMANDS)
    assert hooked is None  # not re-executed
    assert "ros_wheels_bootstrapper" not in modules
    site = {"sitecustomize", "usercustomize", "_distutils_hack"}  # site's own; setuptools' 0.1 ms
    third_party = sorted(
        m for m in modules - site if m.split(".")[0] not in sys.stdlib_module_names
    )
    assert third_party == [], third_party


def test_plan_in_the_commands_environment_is_one_plain_process() -> None:
    """The real command, in the environment ./dev demo and the docs use."""
    argv = ["plan", "--links", "5", "--orientations", "8", "--init", "0,45,315,90,0", "--goal",
            "0,0,90,270,45", "--no-validate", "--json"]  # fmt: skip
    run = subprocess.run(
        [str(COMMANDS), "-X", "importtime", "-m", "planhrc", *argv],
        capture_output=True, text=True, env=_clean_env(), timeout=120, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert json.loads(run.stdout)["length"] == 9
    assert "ros_wheels_bootstrapper" not in run.stderr and "rclpy" not in run.stderr


@pytest.mark.skipif(not ROS.exists(), reason="no .venv-ros: ./dev test makes it")
def test_the_ros_environment_extends_the_commands_one_with_rclpy() -> None:
    code = "import rclpy, planhrc.ros.system, numpy; print(planhrc.__file__)"
    _, hooked, out = _started(ROS, "import planhrc", f"; {code}")
    assert hooked == "1"  # its wheels' hook ran there, and only there
    assert Path(out.strip()).is_relative_to(ROOT / "src")  # the same planhrc, from .venv


def _top_level(site_packages: Path) -> set[str]:
    """The import names a site-packages directory provides (packages, modules, extensions)."""
    names = set()
    for entry in site_packages.iterdir():
        if entry.suffix in (".pth", ".txt") or entry.name.endswith((".dist-info", ".egg-info")):
            continue
        names.add(entry.name.split(".")[0])
    return names - {"__pycache__", "pip", "setuptools", "pkg_resources", "_distutils_hack"}


@pytest.mark.skipif(not ROS.exists(), reason="no .venv-ros: ./dev test makes it")
def test_the_ros_environment_shadows_nothing_of_the_commands_one() -> None:
    """The tests run in .venv-ros and the commands in .venv: they import the same packages (its
    own site-packages come first, so a name in both would be another version, as rosidl_parser's
    lark-parser 0.12 was for pddl's lark 1.x)."""
    ros, base = (
        next(python.parent.parent.glob("lib/python3*/site-packages")) for python in (ROS, COMMANDS)
    )
    assert sorted(_top_level(ros) & _top_level(base)) == []
