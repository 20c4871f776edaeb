"""``planhrc run``, ``demo`` and ``soak``; the loop with the ontology and with camera perception."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from planhrc.app.episode import build_episode, make_perceiver
from planhrc.cli.main import main
from planhrc.execution.trace import DecisionKind as K
from planhrc.execution.trace import read_trace
from planhrc.sim.scenario import load_scenario

FAST = ["--quiet", "--kb", "memory", "--perception", "simulated"]


def test_run_writes_trace_storyboard_and_summary(tmp_path: Path) -> None:
    assert main(["run", "paper-fig16", "--out", str(tmp_path), *FAST]) == 0
    events = read_trace(tmp_path / "trace.jsonl")
    assert events[0]["event"] == "episode" and events[-1]["event"] == "summary"
    decisions = [e for e in events if e["event"] == "decision"]
    assert {"plan", "execute", "goal_reached", "restore"} <= {d["kind"] for d in decisions}
    assert all(d["reason"] and "t" in d and "wall_ms" in d for d in decisions)
    perceptions = [e for e in events if e["event"] == "perception"]
    assert len(perceptions) >= len(decisions) - 2  # every pass perceives first
    assert any(e["event"] == "world" and e["actor"] == "human" for e in events)
    assert any(e["event"] == "motion" and len(e["behaviours"]) == 3 for e in events)
    assert (tmp_path / "storyboard.png").stat().st_size > 1000
    assert json.loads((tmp_path / "summary.json").read_text())["reached"] is True


def test_run_json_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "paper-fig14", "--out", str(tmp_path), "--json", *FAST[1:]]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["reached"] and data["motions"] == 2 and data["optimum"] == 3


def test_demo(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--out", str(tmp_path), *FAST]) == 0
    assert (tmp_path / "trace.jsonl").exists() and (tmp_path / "storyboard.png").exists()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["physical"] and summary["contacts"] == 0
    assert summary["feasible_plans"] == summary["plans"] >= 2
    median, p95, worst = (summary[f"decision_ms_{k}"] for k in ("median", "p95", "max"))
    assert 0 < median <= p95 <= worst and summary["decision_ms_mean"] > 0
    rows = {" ".join(line.split()) for line in capsys.readouterr().out.splitlines()}
    assert f"│ feasible plans │ {summary['plans']}/{summary['plans']} │" in rows
    assert "│ contacts │ 0 (conflicts refused: 0) │" in rows


def test_demo_ignoring_collisions_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["demo", "--out", str(tmp_path), "--ignore-collisions", *FAST]) == 0
    assert json.loads((tmp_path / "summary.json").read_text())["physical"] is False
    assert "ignored (the paper's abstract model)" in capsys.readouterr().out


def test_soak_reports_contacts(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["soak", "--episodes", "4", "--seed", "1", "--no-validate", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["physical"] is True and data["contacts"] == 0 and data["crashed"] == 0


def test_run_with_a_bad_scenario_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "object: {links: 3, orientations: 4}\ninitial: [0, 0, 0]\ngoal: [0, 0, 0]\nrobbot: {}\n"
    )
    assert main(["run", str(bad), "--out", str(tmp_path / "o"), *FAST]) == 2
    err = capsys.readouterr().err.strip()
    assert "unknown key 'robbot'" in err and "\n" not in err


def test_soak_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["soak", "--episodes", "8", "--seed", "2", "--no-validate", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["episodes"] == 8 and data["crashed"] == 0
    assert data["reached_of_reachable"] == data["reachable"]
    for key in (
        "motions_per_episode",
        "steps_over_optimum",
        "replans_per_episode",
        "resumes_per_episode",
        "waits_per_episode",
        "decision_ms_mean",
        "wall_s",
    ):
        assert key in data


def test_the_loop_on_the_ontology() -> None:
    pytest.importorskip("owlready2", reason="the ontology extra is not installed")
    from planhrc.app.episode import ontology_knowledge_base

    sc = dataclasses.replace(load_scenario("paper-fig16"), perception_mode="simulated")
    ep = build_episode(sc, ontology_knowledge_base(sc), knowledge_label="ontology")
    assert ep.run().reached
    memory = build_episode(sc)
    memory.run()
    assert [d.kind for d in ep.trace.decisions] == [d.kind for d in memory.trace.decisions]


def test_the_loop_through_camera_images() -> None:
    pytest.importorskip("cv2", reason="camera perception needs OpenCV: pip install '.[camera]'")
    sc = dataclasses.replace(load_scenario("paper-fig17"), perception_mode="camera")
    ep = build_episode(sc)
    assert ep.perceiver_label.startswith("camera")
    assert ep.run().reached
    assert K.RESUME in [d.kind for d in ep.trace.decisions]


def test_a_camera_episode_leaves_the_simulators_rendering_out_of_its_decisions() -> None:
    """The rendered camera images are the simulator's work: the monitor's clock (a decision's
    time in the trace and summary) runs without what their grabs took, as with a real camera."""
    pytest.importorskip("cv2", reason="camera perception needs OpenCV: pip install '.[camera]'")
    from planhrc.perception.sources import SimulatedFrames

    ep = build_episode(dataclasses.replace(load_scenario("paper-fig17"), perception_mode="camera"))
    frames = ep.monitor.perceiver.frames  # type: ignore[attr-defined]
    assert isinstance(frames, SimulatedFrames)
    before = ep.monitor.timer()
    frames.grab()
    assert frames.render_s > 0
    frames.render_s += 5.0  # as if grabs had taken 5 s more: the clock leaves them out too
    assert ep.monitor.timer() < before - 4.0


def test_auto_perception_says_what_it_chose() -> None:
    sc = load_scenario("paper-fig14")
    ep = build_episode(dataclasses.replace(sc, perception_mode="simulated"))
    _, label = make_perceiver(sc, ep.world)
    assert label.startswith(("camera", "simulated (camera perception unavailable"))
