"""The decision-latency benchmark measures what it says: ontology, camera, rendering taken out."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

pytest.importorskip("cv2", reason="the camera extra is not installed: pip install '.[camera]'")
pytest.importorskip(
    "owlready2", reason="the ontology extra is not installed: pip install '.[ontology]'"
)

SCRIPT = Path(__file__).resolve().parent.parent / "benchmarks" / "decision_latency.py"


def _module():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("decision_latency", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["decision_latency"] = module
    spec.loader.exec_module(module)
    return module


def test_the_benchmark_times_ontology_and_camera_without_rendering() -> None:
    bench = _module()
    from planhrc.sim.scenario import load_scenario

    lat = bench.measure(load_scenario("demo"), 1)
    assert lat.reached == 1 and lat.decisions >= 10
    assert lat.render_ms_per_decision > 0 and lat.read_ms_per_decision > 0
    assert lat.knowledge_ms_per_decision > 0
    assert 0 < lat.median_ms <= lat.p95_ms <= lat.max_ms
    # the decision time holds the reading but not the rendering, which is measured apart
    assert lat.mean_ms >= lat.read_ms_per_decision
    assert "median" in lat.describe() and "p95" in lat.describe()


def test_the_benchmark_can_count_cpu_time_instead() -> None:
    bench = _module()
    from planhrc.sim.scenario import load_scenario

    lat = bench.measure(load_scenario("paper-fig14"), 1, "cpu")
    assert lat.name == "paper-fig14 (cpu)" and lat.reached == 1
    assert 0 < lat.median_ms <= lat.p95_ms <= lat.max_ms
    assert lat.render_ms_per_decision > 0  # CPU time spent rendering, taken out


def test_the_breakdown_splits_decisions_by_kind_and_leaves_val_as_it_was() -> None:
    bench = _module()
    import planhrc.planning.val as val
    from planhrc.sim.scenario import load_scenario

    before = val.validate_plan
    spans = bench.Spans(bench.CLOCKS["wall"])
    lat = bench.measure(load_scenario("demo"), 1, "wall", spans)
    bench._uninstrument()
    assert val.validate_plan is before
    assert len(spans.rows) == lat.decisions
    kinds = {kind for kind, _, _ in spans.rows}
    assert {"plan", "execute"} <= kinds
    for kind, ms, parts in spans.rows:  # the parts are inside the decision's time
        outer = sum(v for k, v in parts.items() if k not in ("read", "follow"))
        assert outer <= ms + 0.5, (kind, ms, parts)
        if kind == "plan":
            assert {"kb.encoding", "kb.store_plan", "planner", "val"} <= parts.keys()
    lines = spans.report(10.0)
    assert lines[0].lstrip().startswith("plan") and "without VAL" in lines[-1]


def test_timed_frames_total_what_the_grabs_took() -> None:
    bench = _module()
    from planhrc.perception.sources import Frame

    ticks = iter([1.0, 1.25, 2.0, 2.5])

    class Source:
        def grab(self) -> Frame:
            return Frame(image=None)  # type: ignore[arg-type]

    timed = bench.TimedFrames(Source(), clock=lambda: next(ticks))
    timed.grab()
    timed.grab()
    assert timed.render_s == 0.75
