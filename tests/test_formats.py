"""The formats others read: each carries its schema version, real outputs of the real commands
validate against the JSON Schema files (planhrc/data/schemas, docs/formats.md), and old traces
still read (the first format, and a run resumed across the formats)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from planhrc import formats
from planhrc.dashboard.replay import TraceFile, TraceProblem, parse_trace
from planhrc.errors import InvalidValueError
from planhrc.execution.trace import decode_trace, read_trace
from planhrc.perception import camera_missing
from planhrc.sim.scenario import load_scenario

ROOT = Path(__file__).parent.parent
V1 = Path(__file__).parent / "fixtures" / "trace-v1-paper-fig17.jsonl"
PACO = Path(__file__).parent / "fixtures" / "paco"
FOREIGN = Path(__file__).parent / "fixtures" / "foreign"


def _planhrc(*argv: str, cwd: Path | None = None, ok: tuple[int, ...] = (0,)) -> str:
    res = subprocess.run(
        [sys.executable, "-m", "planhrc.cli.main", *argv],
        capture_output=True, text=True, timeout=300, check=False, cwd=cwd,
    )  # fmt: skip
    assert res.returncode in ok, (argv, res.returncode, res.stderr[-2000:])
    return res.stdout


def _valid(name: str, document: Any) -> None:
    jsonschema.Draft202012Validator(formats.schema(name)).validate(document)


def _trace(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


@pytest.mark.parametrize("name", sorted(formats.VERSIONS))
def test_every_format_has_a_schema_file_of_its_current_version(name: str) -> None:
    schema = formats.schema(name)
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["$id"].endswith(f"/{name}.schema.json")
    assert f"schema version {formats.VERSIONS[name]}" in schema["title"]
    text = json.dumps(schema)
    assert f'"const": {formats.VERSIONS[name]}' in text  # its schema_version
    assert (ROOT / "docs" / "formats.md").read_text().count(f"{name}.schema.json") >= 1


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """``planhrc run`` of the Figure 17 scenario (a partial motion, uncertain readings, a resume
    from a matching state), its --json summary."""
    out = tmp_path_factory.mktemp("run") / "fig17"
    argv = ["run", "paper-fig17", "--out", str(out), "--kb", "memory", "--json"]
    summary = json.loads(_planhrc(*argv, "--perception", "simulated"))
    return out, summary


def test_a_runs_trace_summary_and_json_validate(run_dir: tuple[Path, dict[str, Any]]) -> None:
    out, printed = run_dir
    events = _trace(out / "trace.jsonl")
    assert events[0]["event"] == "episode" and events[0]["schema_version"] == 2
    kinds = {e["event"] for e in events}
    assert {"episode", "perception", "decision", "motion", "world", "summary"} <= kinds
    for event in events:
        _valid("trace", event)
    saved = json.loads((out / "summary.json").read_text())
    for summary in (saved, printed):
        assert summary["schema_version"] == 1
        _valid("summary", summary)


def test_a_camera_run_validates(tmp_path: Path) -> None:
    if camera_missing() is not None:
        pytest.skip(f"the camera extra is not installed ({camera_missing()})")
    out = tmp_path / "cam"
    _planhrc("run", "paper-fig16", "--out", str(out), "--kb", "memory", "--perception", "camera",
             "--quiet")  # fmt: skip
    for event in _trace(out / "trace.jsonl"):
        _valid("trace", event)


def test_an_optional_field_added_keeps_every_document_valid(
    run_dir: tuple[Path, dict[str, Any]],
) -> None:
    """Adding fields is a compatible change (the physics world will add contacts and a world
    label): no schema forbids a field it does not name."""
    out, summary = run_dir
    _valid("summary", {**summary, "world": "physics", "contacts_by_kind": {"arm-arm": 0}})
    for event in _trace(out / "trace.jsonl"):
        _valid("trace", {**event, "world": "physics"})


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "--links", "5", "--orientations", "8", "--init", "0,45,315,90,0",
         "--goal", "0,0,90,270,45"],
        ["plan", "--links", "3", "--orientations", "4", "--init", "0,0,0", "--goal", "0,180,180"],
        ["plan", "--links", "4", "--orientations", "6", "--init", "0,0,0,0", "--goal", "*,60,*,0",
         "--upstream", "--ignore-collisions", "--no-validate"],
        ["solve", str(PACO / "domains/oriented/domain.pddl"),
         str(PACO / "problems/simple/oriented/3_4_d1/problem_oriented_3_4_d1_n1.pddl")],
        ["solve", str(FOREIGN / "lights-domain.pddl"), str(FOREIGN / "lights-problem.pddl")],
    ],
    ids=["plan", "plan-infeasible", "plan-partial-goal", "solve-published", "solve-general"],
)  # fmt: skip
def test_plan_and_solve_json_and_result_json_validate(argv: list[str], tmp_path: Path) -> None:
    printed = json.loads(_planhrc(*argv, "--json", "--out", str(tmp_path), ok=(0, 1)))
    saved = json.loads((tmp_path / "result.json").read_text())
    for result in (printed, saved):
        assert result["schema_version"] == 1
        _valid("plan-result", result)


def test_perceive_json_validates(tmp_path: Path) -> None:
    if camera_missing() is not None:
        pytest.skip(f"the camera extra is not installed ({camera_missing()})")
    frame = tmp_path / "frame.png"
    _planhrc("perceive-render", "--links", "3", "--orientations", "4", "--angles", "0,90,90",
             "--out", str(frame))  # fmt: skip
    hand = tmp_path / "hand.png"
    _planhrc("perceive-render", "--links", "3", "--orientations", "4", "--angles", "0,90,90",
             "--hand", "0,0", "--out", str(hand))  # fmt: skip
    for image in (frame, hand):
        reading = json.loads(_planhrc("perceive", str(image), "--links", "3", "--orientations",
                                      "4", "--json", ok=(0, 1)))  # fmt: skip
        assert reading["schema_version"] == 1
        _valid("perception", reading)


def test_soak_json_validates() -> None:
    report = json.loads(_planhrc("soak", "--episodes", "2", "--seed", "3", "--json"))
    assert report["schema_version"] == 1
    _valid("soak", report)


def test_the_first_trace_format_still_reads_in_every_reader() -> None:
    events = read_trace(V1)
    assert "schema_version" not in events[0]  # written before versions: format 1
    perceptions, decisions = decode_trace(events, load_scenario("paper-fig17").task.object)
    assert perceptions and decisions
    replay = parse_trace("v1.jsonl", V1.read_text())  # the dashboard's replay
    assert isinstance(replay, TraceFile) and len(replay.events) == len(events)


def test_a_first_format_run_resumes_and_appends_the_current_format(tmp_path: Path) -> None:
    """``run --resume`` (the real command) of a run killed while it wrote the first format: it
    continues; the appended lines, after a resume event and a new header, are format 2, and the
    whole mixed file decodes."""
    run = tmp_path / "old-run"
    run.mkdir()
    lines = V1.read_text().splitlines(keepends=True)
    (run / "trace.jsonl").write_text("".join(lines[:8]))  # killed after the first motion
    scenario = (ROOT / "src/planhrc/data/scenarios/paper-fig17.yaml").read_text()
    record = {"version": 1, "source": "paper-fig17.yaml", "scenario": scenario,
              "perception": "simulated", "kb": "memory"}  # fmt: skip
    (run / "run.json").write_text(json.dumps(record))
    _planhrc("run", "--resume", str(run), "--quiet", ok=(0, 1))
    events = _trace(run / "trace.jsonl")
    assert events[:8] == [json.loads(line) for line in lines[:8]]
    resumed = events[8]
    assert resumed["event"] == "resume" and resumed["schema_version"] == 2
    assert events[9]["event"] == "episode" and events[9]["schema_version"] == 2
    for event in events[8:]:
        _valid("trace", event)
    _, decisions = decode_trace(read_trace(run / "trace.jsonl"),
                                load_scenario("paper-fig17").task.object)  # fmt: skip
    assert len(decisions) > 3 and any(d.source is None for d in decisions)  # both formats


def test_a_trace_of_a_newer_version_is_refused_by_every_reader(tmp_path: Path) -> None:
    path = tmp_path / "new.jsonl"
    header = {"event": "episode", "schema_version": 3, "name": "from the future"}
    path.write_text(json.dumps(header) + "\n")
    message = r"line 1: trace schema_version 3; this planhrc reads 1, 2"
    with pytest.raises(InvalidValueError, match=message):
        read_trace(path)
    replay = parse_trace("new.jsonl", path.read_text())
    assert isinstance(replay, TraceProblem) and "schema_version 3" in replay.message
