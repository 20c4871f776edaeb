"""The README's command snippets run (the quick ones; long benchmarks and ROS are skipped)."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
QUICK = {"plan", "solve", "planners", "perceive-render", "perceive", "ontology", "run"}
SLOW = {
    "bench": "a grid benchmark",
    "soak": "500 episodes",
    "ros": "ROS 2 nodes",
    "dashboard": "a web server until Ctrl-C",
}


def _snippets() -> list[list[str]]:
    text = (ROOT / "README.md").read_text()
    block = text.split("## Commands", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    joined = re.sub(r"\\\n\s*", " ", block)
    out = []
    for line in joined.splitlines():
        line = line.split("  #", 1)[0].strip()
        if line.startswith(".venv/bin/planhrc "):
            out.append(shlex.split(line)[1:])
    return out


SNIPPETS = _snippets()


def test_readme_has_commands() -> None:
    assert len(SNIPPETS) >= 8
    assert (ROOT / "README.md").read_text().splitlines()[2:6] == [  # exactly two commands
        "```bash",
        "./dev demo    # sets up .venv on first use, then runs the simulated cooperation demo",
        "./dev test    # sets up .venv and .venv-ros (ROS 2) on first use, then lint, type check and every test (what CI runs)",
        "```",
    ]


@pytest.mark.parametrize("argv", SNIPPETS, ids=lambda a: " ".join(a[:2]))
def test_readme_snippet_runs(argv: list[str], tmp_path: Path) -> None:
    if argv[0] in SLOW:
        pytest.skip(f"`planhrc {argv[0]}` runs {SLOW[argv[0]]}; its own tests cover it")
    assert argv[0] in QUICK, f"classify the README command {argv[0]!r} as quick or slow"
    (tmp_path / "tests").symlink_to(ROOT / "tests")
    if argv[0] == "perceive":
        subprocess.run(
            [
                sys.executable,
                "-m",
                "planhrc.cli.main",
                "perceive-render",
                "--links",
                "5",
                "--orientations",
                "8",
                "--angles",
                "0,45,90,45,0",
                "--out",
                "frame.png",
            ],
            cwd=tmp_path,
            check=True,
            capture_output=True,
            timeout=120,
        )
    res = subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", *argv],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    if argv[:2] == ["ontology", "check"]:  # the README shows an inconsistent perception: exit 1
        assert res.returncode == 1 and "j2 is perceived in 2 orientations" in res.stdout
    else:
        assert res.returncode == 0, res.stderr[-2000:]
    assert "Traceback" not in res.stderr


def _python_snippet() -> str:
    text = (ROOT / "README.md").read_text()
    return text.split("## From Python", 1)[1].split("```python", 1)[1].split("```", 1)[0]


def test_readme_python_snippet_runs(tmp_path: Path) -> None:
    res = subprocess.run(
        [sys.executable, "-c", _python_snippet()],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    first, second = res.stdout.splitlines()[:2]
    assert first.startswith("solved_optimally VAL valid: True [") and first.count("j") == 4
    assert second.startswith("True {") and "per decision" in second
