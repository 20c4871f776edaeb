"""Hardened edges that are not errors: negative values, labels, caps, bounds, locks, resuming."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import pytest
import yaml

from planhrc.app.episode import build_episode
from planhrc.cli.guard import run_guarded
from planhrc.cli.main import main
from planhrc.locks import StoreBusyError, exclusive
from planhrc.model.pose import ObjectPose
from planhrc.planners.command import CommandPlanner
from planhrc.planning.process import MAX_CAPTURE, run_process
from planhrc.planning.result import Status
from planhrc.sim.human import Act, Intervention, Trigger
from planhrc.sim.resume import ResumePoint, read_events, remaining_script, resume_point
from planhrc.sim.scenario import load_scenario, parse_scenario
from tests.corpus import make_task

PLAN = ["plan", "--links", "3", "--orientations", "4"]


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict:  # type: ignore[type-arg]
    code = main(argv)
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)  # type: ignore[no-any-return]


def test_negative_angles_are_values_not_options(capsys: pytest.CaptureFixture[str]) -> None:
    data = _json(capsys, [*PLAN, "--init", "-90,270,90", "--goal", "270,0,90", "--json"])
    assert data["status"] == "solved_optimally" and data["length"] == 1


def test_negative_limits_are_values_too(capsys: pytest.CaptureFixture[str]) -> None:
    argv = [*PLAN, "--init", "0,0,0", "--goal", "0,90,-90", "--json", "--limits", "-90:90"]
    assert _json(capsys, argv)["length"] == 2
    argv = [*PLAN, "--init", "0,0,0", "--goal", "0,-90,0", "--limits", "j2=-90:90", "--json"]
    assert _json(capsys, argv)["length"] == 1


def test_debug_is_accepted_after_the_subcommand(capsys: pytest.CaptureFixture[str]) -> None:
    argv = [*PLAN, "--init", "0,0,0", "--goal", "0,90,0", "--json", "--debug"]
    assert _json(capsys, argv)["length"] == 1


def test_an_interruption_is_one_line_and_the_signal_code(
    capsys: pytest.CaptureFixture[str],
) -> None:
    def interrupted() -> int:
        raise KeyboardInterrupt

    assert run_guarded(argparse.Namespace(command="run"), interrupted) == 130
    assert capsys.readouterr().err == "planhrc run: interrupted by SIGINT\n"


@pytest.mark.parametrize("name", ["/abs/elsewhere", "../../escape", "..", ".hidden", "a/b/c"])
def test_a_scenario_name_is_a_label_never_a_path(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    work = tmp_path / "deep" / "work"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    text = "object: {links: 3, orientations: 4}\ninitial: [0, 90, 90]\ngoal: [0, 0, 0]\n"
    scenario = work / "s.yaml"
    scenario.write_text(f"name: {json.dumps(name)}\n" + text)
    argv = ["run", str(scenario), "--quiet", "--kb", "memory", "--perception", "simulated"]
    assert main(argv) == 0
    written = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("trace.jsonl"))
    assert len(written) == 1 and written[0].parts[:4] == (
        "deep",
        "work",
        "planhrc-run",
        written[0].parts[3],
    )
    assert not Path("/abs/elsewhere").exists()


def test_captured_output_is_capped_head_and_tail(tmp_path: Path) -> None:
    big = MAX_CAPTURE * 4
    code = (
        "import sys; sys.stdout.write('HEAD'); sys.stdout.flush(); "
        f"sys.stdout.buffer.write(b'x' * {big}); sys.stdout.write('TAIL')"
    )
    res = run_process([sys.executable, "-c", code], cwd=tmp_path, timeout_s=60)
    assert res.stdout.startswith("HEAD") and res.stdout.endswith("TAIL")
    assert len(res.stdout) <= MAX_CAPTURE + 200 and "bytes of output dropped" in res.stdout


@pytest.mark.parametrize(
    ("template", "why"),
    [
        ("sh -c 'ln -s /dev/zero \"$0\"' {plan} {domain} {problem}", "device"),
        ("sh -c 'mkfifo \"$0\"' {plan} {domain} {problem}", "FIFO"),
        ("sh -c 'truncate -s 40M \"$0\"' {plan} {domain} {problem}", "larger than"),
    ],
)
def test_a_plan_file_that_is_not_a_plan_is_refused_quickly(template: str, why: str) -> None:
    planner = CommandPlanner.from_template(template)
    t0 = time.monotonic()
    from planhrc.pddl.encoding import Encoding

    result = planner.solve(Encoding.native(make_task(3, 4, [0, 90, 90], [0, 0, 0])), 30.0)
    assert result.status is Status.ERROR and why in result.reason, result.reason
    assert time.monotonic() - t0 < 20


def test_a_scenario_has_a_wall_clock_bound(tmp_path: Path) -> None:
    """An always-failing, slow planner: the episode stops at its wall-clock limit (whether the
    limit comes during the plans or while it waits for help after them, as on a loaded host)."""
    slow = f"command:{sys.executable} -c 'import time; time.sleep(0.2)' {{domain}} {{problem}} {{plan}}"
    text = yaml.safe_dump(
        {
            "object": {"links": 3, "orientations": 4},
            "initial": [0, 90, 90],
            "goal": [0, 0, 0],
            "planner": slow,
            "perception": {"mode": "simulated"},
            "timing": {
                "wall_limit_s": 1.0,
                "wait_s": 0.5,
                "help_wait_s": 400000,  # after 3 failed plans it asks, and waits until the limit
                "time_limit_s": 500000,
                "max_decisions": 1000000,
            },
        }
    )
    episode = build_episode(parse_scenario(text, "slow.yaml"))
    t0 = time.monotonic()
    summary = episode.run()
    assert summary.end_reason == "wall-clock limit" and not summary.reached
    assert time.monotonic() - t0 < 10


def test_one_writer_per_store(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "kb.sqlite3"
    with exclusive(db, "the knowledge base"):
        busy = pytest.raises(StoreBusyError, match="being written by another planhrc process")
        with busy, exclusive(db, "the knowledge base"):
            pass
        argv = [
            "ontology",
            "plan",
            "--db",
            str(db),
            *PLAN[1:],
            "--init",
            "0,0,0",
            "--goal",
            "0,90,0",
        ]
        assert main(argv) == 2
        assert "being written by another planhrc process" in capsys.readouterr().err
    with exclusive(db, "the knowledge base"):  # released with the first holder
        pass


def test_a_partial_last_trace_line_is_cut_on_resume(tmp_path: Path) -> None:
    trace = tmp_path / "trace.jsonl"
    trace.write_text('{"event": "episode"}\n{"event": "decision", "t": 1}\n{"event": "mot')
    assert [e["event"] for e in read_events(trace)] == ["episode", "decision"]
    assert trace.read_text().endswith('{"event": "mot')  # reading alone changes nothing
    read_events(trace, repair=True)
    assert trace.read_text().endswith('"t": 1}\n')


def test_the_trace_restores_the_true_pose(tmp_path: Path) -> None:
    scenario = load_scenario("paper-fig16")
    with (tmp_path / "trace.jsonl").open("w") as stream:
        episode = build_episode(scenario, stream=stream)
        episode.run()
    point = resume_point(read_events(tmp_path / "trace.jsonl"), scenario)
    truth = episode.world.pose
    assert point.pose.base == pytest.approx(truth.base, abs=1e-3)
    assert point.pose.angles == pytest.approx(truth.angles, abs=1e-2)
    assert point.motions == len(episode.trace.motions)
    last = max(e["t"] for e in episode.trace.events if "t" in e)
    assert point.time == pytest.approx(last) and point.time <= episode.world.now()


def test_the_script_keeps_only_what_is_still_to_come() -> None:
    at = Intervention(Trigger.AT, 5.0, Act.TURN, degrees=10)
    later = Intervention(Trigger.AT, 50.0, Act.TURN, degrees=10)
    step1 = Intervention(Trigger.DURING_STEP, 1, Act.TURN, degrees=10)
    step3 = Intervention(Trigger.DURING_STEP, 3, Act.TURN, degrees=10)
    after = Intervention(Trigger.AFTER_GOAL, 4.0, Act.TURN, degrees=10)
    obj = load_scenario("paper-fig16").task.object
    point = ResumePoint(10.0, ObjectPose(obj, (0.0, 0.0), (0.0, 0.0, 0.0)), 2, 5.0, 30)
    left = remaining_script((at, later, step1, step3, after), point)
    assert left == (later, Intervention(Trigger.DURING_STEP, 1, Act.TURN, degrees=10))
