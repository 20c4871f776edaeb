"""Scenario files: YAML, checked against a JSON schema, with one-line errors naming the key."""

from __future__ import annotations

import importlib.resources
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from planhrc.errors import InvalidValueError, PlanhrcError, deprecations_held
from planhrc.files import read_input_text
from planhrc.model.articulated import ArticulatedObject
from planhrc.model.configuration import Configuration, Frame, Goal
from planhrc.model.geometry import Geometry
from planhrc.model.geometry_spec import (
    ANCHORED_UPSTREAM,
    OBSTACLES_SCHEMA,
    POLYGON_SCHEMA,
    centred_base,
    geometry_of,
)
from planhrc.model.material import WOOD, ObjectPhysics
from planhrc.model.objectspec import OBJECT_SCHEMA, base_of, material_of, object_of
from planhrc.model.perception import safe_tolerance
from planhrc.model.rotation import MotionModel
from planhrc.model.task import Formulation, PlanningTask
from planhrc.perception import CAMERA_MIN_TOLERANCE_DEG
from planhrc.sim.human import Act, Intervention, OperatorSettings, Trigger
from planhrc.sim.perceiver import PerceptionNoise, tolerance_problem
from planhrc.sim.robot import Durations, Fault, FaultKind, FaultRates
from planhrc.yamlinput import YAMLInputError, check_numbers, load_yaml, schema_problem

#: The planner's default budget per decision: the feasible search returns its best plan by then.
PLAN_BUDGET_S = 5.0
MAX_TICKS = 1e7  # simulation ticks in one episode


#: The worlds an episode can run in: the kinematic one (the paper's model, the default) and the
#: MuJoCo cell with Baxter (``planhrc.sim.physics``, the ``physics`` extra).
WORLDS = ("kinematic", "physics")


class ScenarioError(InvalidValueError):
    """A scenario file that cannot be read or does not describe a valid episode."""


_BIG = 1e6  # metres, degrees, seconds: no tabletop episode needs more
_NUM = {"type": "number", "minimum": -_BIG, "maximum": _BIG}
_POS = {"type": "number", "exclusiveMinimum": 0, "maximum": _BIG}
_NONNEG = {"type": "number", "minimum": 0, "maximum": _BIG}
_PROB = {"type": "number", "minimum": 0, "maximum": 1}
_ANGLES = {
    "type": "array",
    "items": {"type": ["number", "string"], "maxLength": 64},
    "minItems": 1,
    "maxItems": 64,
}


def _obj(props: dict[str, Any], required: tuple[str, ...] = ()) -> dict[str, Any]:
    return {
        "type": "object",
        "additionalProperties": False,
        "properties": props,
        "required": list(required),
    }


_INTERVENTION = _obj(
    {
        "at": _NONNEG,
        "during_step": {"type": "integer", "minimum": 1},
        "fraction": _PROB,
        "after_goal": _NONNEG,
        "on_request": _NONNEG,
        "rotate": _obj(
            {
                "joint": {"type": "integer", "minimum": 1},
                "degrees": _NUM,
                "upstream": {"type": "boolean"},
            },
            ("joint", "degrees"),
        ),
        "turn": _obj({"degrees": _NUM}, ("degrees",)),
        "move": _obj({"dx": _NUM, "dy": _NUM}),
        "complete_partial": {"const": True},
    }
)

SCHEMA: dict[str, Any] = _obj(
    {
        "name": {"type": "string"},
        "description": {"type": "string"},
        "seed": {"type": "integer", "minimum": 0, "maximum": 2**32 - 1},
        "object": OBJECT_SCHEMA,
        "ignore_collisions": {"type": "boolean"},
        "table": POLYGON_SCHEMA,
        "obstacles": OBSTACLES_SCHEMA,
        "frame": {"enum": ["relative", "absolute"]},
        "formulation": {"enum": ["relative", "absolute"]},
        "upstream": {"type": "boolean"},
        "initial": _ANGLES,
        "goal": _ANGLES,
        "planner": {"type": "string"},
        "world": {"enum": list(WORLDS)},
        "timeout_s": _POS,
        "validate": {"type": "boolean"},
        "robot": _obj(
            {
                "durations": _obj(
                    {
                        k: _NONNEG
                        for k in ("grasp_hold_s", "grasp_move_s", "rotate_per_90_s", "release_s")
                    }
                ),
                "faults": {
                    "type": "array",
                    "items": _obj(
                        {
                            "kind": {"enum": [k.value for k in FaultKind]},
                            "motion": {"type": "integer", "minimum": 1},
                            "fraction": {
                                "type": "number",
                                "exclusiveMinimum": 0,
                                "exclusiveMaximum": 1,
                            },
                        },
                        ("kind", "motion"),
                    ),
                },
                "random_faults": _obj({k.value: _PROB for k in FaultKind}),
            }
        ),
        "perception": _obj(
            {
                "mode": {"enum": ["auto", "simulated", "camera"]},
                "sigma_deg": _NONNEG,
                "occlusion": _PROB,
                "tolerance_deg": _POS,
            }
        ),
        "human": _obj(
            {
                "script": {"type": "array", "items": _INTERVENTION},
                "random": _obj(
                    {
                        "rate_per_s": _NONNEG,
                        "budget": {"type": "integer", "minimum": 0},
                        "active_s": _NONNEG,
                        "helps": {"type": "boolean"},
                        "help_delay_s": _NONNEG,
                    }
                ),
            }
        ),
        "timing": _obj(
            {
                "tick_s": {"type": "number", "minimum": 0.001, "maximum": 60},
                "wait_s": _POS,
                "idle_s": _POS,
                "settle_s": _NONNEG,
                "time_limit_s": _POS,
                "max_decisions": {"type": "integer", "minimum": 1, "maximum": 1_000_000},
                "wall_limit_s": _POS,
                "help_wait_s": _POS,
            }
        ),
    },
    ("object", "initial", "goal"),
)


@dataclass(frozen=True)
class Timing:
    """Simulation tick, the monitor's waits, and when an episode ends."""

    tick_s: float = 0.1
    wait_s: float = 1.0
    idle_s: float = 1.0
    settle_s: float = 3.0
    time_limit_s: float = 600.0
    max_decisions: int = 2000
    wall_limit_s: float = 900.0  # real seconds, whatever the simulated clock says
    #: how long the robot waits for help once it asked and no human has anything left to do
    help_wait_s: float = 30.0


@dataclass(frozen=True)
class Scenario:
    """Everything one cooperation episode needs, validated."""

    name: str
    description: str
    task: PlanningTask
    planner: str = "builtin"
    timeout_s: float = PLAN_BUDGET_S
    validate: bool = True
    base: tuple[float, float] | None = None
    durations: Durations = field(default_factory=Durations)
    faults: tuple[Fault, ...] = ()
    fault_rates: FaultRates = field(default_factory=FaultRates)
    perception_mode: str = "auto"
    noise: PerceptionNoise = field(default_factory=PerceptionNoise)
    script: tuple[Intervention, ...] = ()
    operator: OperatorSettings | None = None
    timing: Timing = field(default_factory=Timing)
    seed: int = 0
    physics: ObjectPhysics = WOOD
    world: str = "kinematic"

    @property
    def start_base(self) -> tuple[float, float]:
        """Where j1 lies at the start: the file's ``base``, or the object centred on the origin."""
        return self.base if self.base is not None else centred_base(self.task.object)


def schema_error(data: Any) -> str | None:
    """The first schema violation as ``key: what is wrong; what is valid``, or None."""
    return schema_problem(SCHEMA, data)


def _build(d: dict[str, Any], src: str) -> Scenario:
    o = d["object"]
    try:
        obj = object_of(o, src, "object")
        base = base_of(o, src, "object")
        material = material_of(o, src, "object")
    except InvalidValueError as exc:  # the message names the file and the key
        raise ScenarioError(str(exc)) from None
    where = "frame"
    try:
        frame = Frame(d.get("frame", "relative"))
        where = "initial"
        init = Configuration.from_angles(obj, frame, d["initial"])
        where = "goal"
        goal = Goal.from_angles(obj, frame, d["goal"])
        where = "upstream"
        if obj.anchored and d.get("upstream", False) and not d.get("ignore_collisions", False):
            raise ScenarioError(ANCHORED_UPSTREAM)
        start = base or centred_base(obj)
        geometry = _geometry(d, obj, start, src)
        where = "formulation"
        task = PlanningTask(
            obj,
            init,
            goal,
            Formulation(d.get("formulation", "relative")),
            MotionModel.for_object(obj, upstream=d.get("upstream", False)),
            d.get("name", "scenario"),
            geometry,
        )
        where = "human.script"
        script = tuple(
            _intervention(iv, i, obj.n) for i, iv in enumerate(d.get("human", {}).get("script", []))
        )
        where = "robot"
        r = d.get("robot", {})
        faults = tuple(
            Fault(FaultKind(f["kind"]), f["motion"], f.get("fraction", 0.5))
            for f in r.get("faults", [])
        )
        p = d.get("perception", {})
        where = "perception"
        noise = PerceptionNoise(
            p.get("sigma_deg", 0.0), p.get("occlusion", 0.0), p.get("tolerance_deg", 10.0)
        )
        impossible = _tolerance_problem(noise, p.get("mode", "auto"), obj)
        if impossible is not None:
            raise ScenarioError(impossible)
    except ScenarioError as exc:
        if str(exc).startswith(f"{src}: "):
            raise
        raise ScenarioError(f"{src}: {where}: {exc}") from None
    except PlanhrcError as exc:
        raise ScenarioError(f"{src}: {where}: {exc}") from None
    h = d.get("human", {})
    return Scenario(
        name=d.get("name", Path(src).stem),
        description=d.get("description", ""),
        task=task,
        planner=d.get("planner", "builtin"),
        timeout_s=d.get("timeout_s", PLAN_BUDGET_S),
        validate=d.get("validate", True),
        base=base,
        durations=Durations(**r.get("durations", {})),
        faults=faults,
        fault_rates=FaultRates(**r.get("random_faults", {})),
        perception_mode=p.get("mode", "auto"),
        noise=noise,
        script=script,
        operator=OperatorSettings(**h["random"]) if "random" in h else None,
        timing=Timing(**d.get("timing", {})),
        seed=d.get("seed", 0),
        physics=material,
        world=d.get("world", "kinematic"),
    )


def _tolerance_problem(noise: PerceptionNoise, mode: str, obj: ArticulatedObject) -> str | None:
    """Why the scenario's perception could never be certain: a tolerance finer than the camera
    reads (``camera``, or ``auto``, which may pick it), or than the simulated perceiver's noise
    allows (``simulated``, or ``auto``)."""
    if mode != "simulated":
        tol = safe_tolerance(obj.orientations, noise.tolerance_deg)
        if tol < CAMERA_MIN_TOLERANCE_DEG:
            return (
                f"tolerance_deg {noise.tolerance_deg:g} is finer than the camera reads (its angle "
                f"error is 0.05-0.12 deg): give at least {CAMERA_MIN_TOLERANCE_DEG:g}"
                + (", or mode: simulated" if mode == "auto" else "")
            )
    if mode == "camera":
        return None
    return tolerance_problem(noise, obj.orientations, obj.n)


def _geometry(
    d: dict[str, Any], obj: ArticulatedObject, base: tuple[float, float], src: str
) -> Geometry | None:
    """The physical model of the file (docs/spec.md §8); None with ``ignore_collisions: true``."""
    spec: dict[str, Any] = {k: d[k] for k in ("ignore_collisions", "table", "obstacles") if k in d}
    if "max_fold" in d["object"]:
        spec["max_fold"] = d["object"]["max_fold"]
    try:
        return geometry_of(spec, obj, base)
    except InvalidValueError as exc:  # the message names the key
        raise ScenarioError(f"{src}: {exc}") from None


def _intervention(iv: dict[str, Any], i: int, n: int) -> Intervention:
    triggers = [t for t in Trigger if t.value in iv]
    acts = [a for a in Act if a.value in iv]
    if len(triggers) != 1:
        raise ScenarioError(
            f"[{i}]: give exactly one trigger of at, during_step, after_goal, on_request"
        )
    if len(acts) != 1:
        raise ScenarioError(
            f"[{i}]: give exactly one action of rotate, complete_partial, turn, move"
        )
    trig, act = triggers[0], acts[0]
    spec = iv[act.value] if isinstance(iv[act.value], dict) else {}
    joint = int(spec.get("joint", 0))
    if act is Act.ROTATE and not 1 <= joint <= n:
        raise ScenarioError(f"[{i}].rotate.joint: j{joint} is not in j1..j{n}")
    return Intervention(
        trig,
        float(iv[trig.value]),
        act,
        float(iv.get("fraction", 0.5)),
        joint,
        float(spec.get("degrees", 0.0)),
        bool(spec.get("upstream", False)),
        float(spec.get("dx", 0.0)),
        float(spec.get("dy", 0.0)),
    )


def parse_scenario(text: str, src: str = "scenario") -> Scenario:
    """A scenario from YAML text; every error is one line naming the key (and shown alone: the
    file's deprecation warnings are said only when it is otherwise valid)."""
    with deprecations_held():
        return _parse(text, src)


def _parse(text: str, src: str) -> Scenario:
    try:
        data = load_yaml(text, src)
        check_numbers(data, src)
    except YAMLInputError as exc:
        raise ScenarioError(str(exc)) from None
    problem = schema_error(data)
    if problem is not None:
        raise ScenarioError(f"{src}: {problem}")
    scenario = _build(data, src)
    t = scenario.timing
    if t.time_limit_s / t.tick_s > MAX_TICKS:
        raise ScenarioError(
            f"{src}: timing: time_limit_s / tick_s is {t.time_limit_s / t.tick_s:.3g} ticks; "
            f"at most {MAX_TICKS:g} (a longer tick or a shorter time limit)"
        )
    return scenario


def shipped_scenarios() -> dict[str, str]:
    """Names and descriptions of the scenarios shipped with planhrc."""
    root = importlib.resources.files("planhrc") / "data" / "scenarios"
    out = {}
    for entry in sorted(root.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".yaml"):
            data = yaml.safe_load(entry.read_text())
            out[entry.name[:-5]] = str(data.get("description", "")).strip().splitlines()[0]
    return out


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A scenario from a file, or a shipped one by name."""
    path = Path(name_or_path)
    if (path.exists() and not path.is_dir()) or path.suffix in (".yaml", ".yml", ".json"):
        return parse_scenario(read_input_text(path, "scenario", limit=1 << 20), str(path))
    root = importlib.resources.files("planhrc") / "data" / "scenarios"
    entry = root / f"{name_or_path}.yaml"
    if entry.is_file():
        return parse_scenario(entry.read_text(), f"{name_or_path}.yaml")
    names = ", ".join(shipped_scenarios())
    raise ScenarioError(
        f"no scenario file or shipped scenario {str(name_or_path)!r}; shipped: {names}"
    )
