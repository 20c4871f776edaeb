"""The files the bad-input cases read: broken scenarios, damaged run directories, odd files.

``make_inputs`` fills the directory that the cases of ``tests/badinputs.py`` call ``{in}``.
"""

from __future__ import annotations

import os
import random
import sqlite3
import struct
import zlib
from pathlib import Path

PACO = Path(__file__).parent / "fixtures" / "paco"
GOOD_RECORD = (
    '{"version": 1, "source": "s.yaml", "kb": "memory", "scenario": '
    '"object: {links: 3, orientations: 4}\\ninitial: [0, 90, 90]\\ngoal: [0, 0, 0]\\n"}'
)
EPISODE = '{"event": "episode", "name": "s"}\n'
# run directories that ``run --resume`` must refuse: name → {file: text}
RUN_DIRS: dict[str, dict[str, str]] = {
    "no-record": {"trace.jsonl": EPISODE},
    "no-trace": {"run.json": GOOD_RECORD},
    "record-garbage": {"run.json": "xx", "trace.jsonl": EPISODE},
    "record-list": {"run.json": "[1]", "trace.jsonl": EPISODE},
    "record-version": {"run.json": '{"version": 2, "scenario": ""}', "trace.jsonl": EPISODE},
    "record-bad-scenario": {
        "run.json": '{"version": 1, "scenario": "object: [", "source": "s"}',
        "trace.jsonl": EPISODE,
    },
    "trace-not-events": {"run.json": GOOD_RECORD, "trace.jsonl": "[1, 2]\n"},
    "trace-garbage": {"run.json": GOOD_RECORD, "trace.jsonl": "{not json\n" + EPISODE},
    "trace-newer-version": {
        "run.json": GOOD_RECORD,
        "trace.jsonl": '{"event": "episode", "schema_version": 99, "name": "s"}\n',
    },
    "trace-version-text": {
        "run.json": GOOD_RECORD,
        "trace.jsonl": '{"event": "episode", "schema_version": "2", "name": "s"}\n',
    },
    "trace-wrong-links": {
        "run.json": GOOD_RECORD,
        "trace.jsonl": EPISODE + '{"event": "world", "t": 1, "angles": [0], "base": [0, 0]}\n',
    },
    "finished": {
        "run.json": GOOD_RECORD,
        "trace.jsonl": EPISODE,
        "summary.json": '{"reached": true, "interrupted": false}',
    },
}
SCENARIOS: dict[str, str] = {
    "not-yaml": "object: {links: 3\n",
    "tab": "object:\n\t links: 3\n",
    "list": "- 1\n- 2\n",
    "scalar": "42\n",
    "empty-doc": "",
    "alias-bomb": "a: &a [x, x, x, x, x, x, x, x, x]\n"
    + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefgh", "bcdefghi", strict=True)
    )
    + "object: *i\n",
    "recursive": "object: &o {links: 3, x: *o}\n",
    "deep": "object: " + "[" * 5000 + "]" * 5000 + "\n",
    "nan-tick": "{base} timing: {{tick_s: .nan}}\n",
    "inf-limit": "{base} timing: {{time_limit_s: .inf}}\n",
    "tiny-tick": "{base} timing: {{tick_s: 1.0e-9}}\n",
    "many-ticks": "{base} timing: {{tick_s: 0.001, time_limit_s: 1000000}}\n",
    "neg-duration": "{base} robot: {{durations: {{grasp_hold_s: -1}}}}\n",
    "nan-sigma": "{base} perception: {{sigma_deg: .nan}}\n",
    "inf-sigma": "{base} perception: {{sigma_deg: -.inf}}\n",
    "huge-int": "{base} seed: " + "9" * 5000 + "\n",
    "neg-seed": "{base} seed: -1\n",
    "big-seed": "{base} seed: 4294967296\n",
    "huge-float": "{base} timeout_s: 1.0e+5000\n",
    "zero-timeout": "{base} timeout_s: 0\n",
    "links-0": "object: {{links: 0, orientations: 4}}\ninitial: [0]\ngoal: [0]\n",
    "links-65": "object: {{links: 65, orientations: 4}}\ninitial: [0]\ngoal: [0]\n",
    "links-str": "object: {{links: three, orientations: 4}}\ninitial: [0]\ngoal: [0]\n",
    "orient-2": "object: {{links: 1, orientations: 2}}\ninitial: [0]\ngoal: [0]\n",
    "both-o": "object: {{links: 1, orientations: 4, angles: [0, 90]}}\ninitial: [0]\ngoal: [0]\n",
    "init-count": "object: {{links: 3, orientations: 4}}\ninitial: [0]\ngoal: [0, 0, 0]\n",
    "init-nan": "object: {{links: 1, orientations: 4}}\ninitial: [.nan]\ngoal: [0]\n",
    "init-bigexp": "object: {{links: 1, orientations: 4}}\ninitial: ['1e100000000']\ngoal: [0]\n",
    "init-long": "object: {{links: 1, orientations: 4}}\ninitial: ['"
    + "1" * 100
    + "']\ngoal: [0]\n",
    "init-many": "object: {{links: 1, orientations: 4}}\ninitial: ["
    + "0, " * 100
    + "0]\ngoal: [0]\n",
    "unknown-key": "{base} colour: red\n",
    "unknown-nested": "{base} timing: {{tick: 1}}\n",
    "bad-planner": "{base} planner: nosuch\n",
    "empty-member": "{base} planner: 'builtin,,builtin'\n",
    "bad-limits": "object: {{links: 2, orientations: 4, limits: {{j2: '90:-90:0'}}}}\n"
    "initial: [0, 0]\ngoal: [0, 0]\n",
    "limits-j9": "object: {{links: 2, orientations: 4, limits: {{j9: '-90:90'}}}}\n"
    "initial: [0, 0]\ngoal: [0, 0]\n",
    "script-joint": "{base} human: {{script: [{{at: 1, rotate: {{joint: 9, degrees: 90}}}}]}}\n",
    "script-two": "{base} human: {{script: [{{at: 1, after_goal: 2, turn: {{degrees: 9}}}}]}}\n",
    "script-none": "{base} human: {{script: [{{at: 1}}]}}\n",
    "script-nan": "{base} human: {{script: [{{at: .nan, turn: {{degrees: 9}}}}]}}\n",
    "fault-frac": "{base} robot: {{faults: [{{kind: obstructed, motion: 1, fraction: 1}}]}}\n",
    "base-inf": "object: {{links: 1, orientations: 4, base: [.inf, 0]}}\ninitial: [0]\ngoal: [0]\n",
    "mode": "{base} perception: {{mode: psychic}}\n",
    "long-error": "{base} planner: " + "x" * 100_000 + "\n",
    "not-utf8-name": "{base} name: 'ok'\ndescription: 1\n",
    "old-form-and-wrong": "object: {{links: 3, angles: [0, 90, 180, 270]}}\n"
    "initial: [0, 90, 90]\ngoal: [0, 0, 45]\n",
    "tolerance-tiny": "{base} perception: {{mode: simulated, tolerance_deg: 1.0e-300}}\n",
    "tolerance-camera": "{base} perception: {{mode: camera, tolerance_deg: 0.01}}\n",
    "tolerance-noise": "{base} perception: {{mode: simulated, sigma_deg: 2, tolerance_deg: 0.1}}\n",
}
#: Malformed problems of the published relative domain: the fixture's text, one edit each.
PROBLEM_EDITS: dict[str, tuple[str, str]] = {
    "two-orientations": ("(HasAngle angle180 joint2)", "(HasAngle angle180 joint2) (HasAngle angle0 joint2)"),
    "no-orientation": ("(HasAngle angle180 joint2)", ""),
    "undeclared-object": ("(Connected joint2 link3)", "(Connected joint2 link9)"),
    "wrong-type": ("(HasAngle angle180 joint2)", "(HasAngle joint1 joint2)"),
    "wrong-arity": ("(HasAngle angle180 joint2)", "(HasAngle angle180 joint2 joint1)"),
    "undeclared-type": ("joint1 joint2 - joint", "joint1 joint2 - hinge"),
}  # fmt: skip
SCENARIO_BASE = "object: {links: 3, orientations: 4}\ninitial: [0, 90, 90]\ngoal: [0, 0, 0]\n"


def scenario_text(name: str) -> str:
    """The text of one bad scenario."""
    text = SCENARIOS[name]
    if "{base}" in text or "{{" in text:
        text = text.replace("{base} ", SCENARIO_BASE).replace("{{", "{").replace("}}", "}")
    return text


def _png_claiming(width: int, height: int) -> bytes:
    """A PNG whose header claims ``width`` × ``height`` pixels (a decompression bomb's header)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = zlib.compress(b"\0" * 64)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


def make_inputs(d: Path) -> None:
    """Fill ``d`` with the prepared bad (and a few good) input files the cases name as {in}."""
    from planhrc.cli.main import main

    (d / "a-file").write_text("just text\n")
    (d / "a-dir").mkdir()
    os.mkfifo(d / "fifo")
    (d / "zero-link").symlink_to("/dev/zero")
    with (d / "huge").open("wb") as fh:  # sparse: larger than every cap, costs no disk
        fh.truncate(80 * 1024 * 1024)
    (d / "latin1").write_bytes("(define (domain caf\xe9)) name: caf\xe9\n".encode("latin-1"))
    (d / "empty").write_bytes(b"")
    (d / "empty-db").write_bytes(b"")
    (d / "garbage").write_bytes(random.Random(14).randbytes(4096))
    names = ("a-dir", "fifo", "zero-link", "huge", "latin1", "empty", "garbage")
    for name, suffix in [(n, s) for n in names for s in (".yaml", ".csv")]:
        twin, src = d / f"{name}{suffix}", d / name  # the same files, named as inputs of a kind
        if src.is_symlink():
            twin.symlink_to(os.readlink(src))
        elif src.is_dir():
            twin.mkdir()
        elif name == "fifo":
            os.mkfifo(twin)
        elif name == "huge":
            with twin.open("wb") as fh:
                fh.truncate(80 * 1024 * 1024)
        else:
            twin.write_bytes(src.read_bytes())
    (d / "plain.png").write_text("not an image\n")
    (d / "nan.json").write_text('{"links": 3, "orientations": 4, "length": NaN}')
    (d / "bad.json").write_text('{"links": 3,')
    (d / "bomb.png").write_bytes(_png_claiming(65535, 65535))
    (d / "object.yaml").write_text("links: 3\norientations: 4\n")
    (d / "other.csv").write_text("a,b,c\n1,2,3\n")
    with sqlite3.connect(d / "foreign.sqlite3") as db:
        db.execute("CREATE TABLE t (x)")
    assert main(["perceive-render", "--links", "3", "--orientations", "4", "--angles",
                 "0,90,90", "--out", str(d / "good.png")]) == 0  # fmt: skip
    for name, files in RUN_DIRS.items():
        (d / "runs" / name).mkdir(parents=True)
        for filename, text in files.items():
            (d / "runs" / name / filename).write_text(text)
    (d / "truncated.png").write_bytes((d / "good.png").read_bytes()[:2000])
    problem = (PACO / "problems/simple/relative/3_4_d1/problem_relative_3_4_d1_n1.pddl").read_text()
    for name, (old, new) in PROBLEM_EDITS.items():
        assert old in problem, name
        (d / f"problem-{name}.pddl").write_text(problem.replace(old, new, 1))
    scen = d / "scenarios"
    scen.mkdir()
    for name in SCENARIOS:
        (scen / f"{name}.yaml").write_text(scenario_text(name))


def snapshot(root: Path) -> dict[str, tuple[int, int, int]]:
    """Every entry under ``root`` with its mode, size and modification time (lstat: no reads)."""
    out = {}
    for base, dirs, files in os.walk(root):
        for name in dirs + files:
            st = os.lstat(Path(base) / name)
            out[str(Path(base, name).relative_to(root))] = (st.st_mode, st.st_size, st.st_mtime_ns)
    return out
