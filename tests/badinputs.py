"""The bad-input corpus: every subcommand, every number, path and input file, done wrong.

Each case is ``(id, argv)``; ``{out}`` stands for a path in the test's empty working directory
(which must stay empty) and ``{in}`` for the shared directory of prepared input files (which must
stay unchanged). Every case must end in exit code 2 and exactly one line on stderr.
"""

from __future__ import annotations

from pathlib import Path

from tests.badfiles import PROBLEM_EDITS, RUN_DIRS, SCENARIOS

PACO = Path(__file__).parent / "fixtures" / "paco"
DOMAIN = str(PACO / "domains/relative/domain.pddl")
PROBLEM = str(PACO / "problems/simple/relative/3_4_d1/problem_relative_3_4_d1_n1.pddl")

PLAN = ["plan", "--links", "3", "--orientations", "4", "--init", "0,270,90", "--goal", "0,0,90"]
SOLVE = ["solve", DOMAIN, PROBLEM]
RUN = ["run", "paper-fig16", "--quiet", "--kb", "memory", "--perception", "simulated"]
SOAK = ["soak", "--episodes", "1"]
BENCH = ["bench", "--links", "4", "--orientations", "3", "--runs", "1", "--no-plots"]
PERCEIVE = ["perceive", "{in}/good.png", "--links", "3", "--orientations", "4"]
RENDER = ["perceive-render", "--links", "3", "--orientations", "4", "--angles", "0,90,90"]
PBENCH = ["perceive-bench", "--frames", "1", "--sweeps", "noise"]
OPLAN = ["ontology", "plan", *PLAN[1:]]
OBENCH = ["ontology", "bench", "--links", "3", "--orientations", "4", "--steps", "2"]

COUNT_BAD = ["0", "-1", "nan", "1.5", "abc", "", "1e3", "99999999999999999999", "1" + "0" * 5000]
SEED_BAD = ["-1", "nan", "4294967296", "abc", "", "1" + "0" * 5000, "0x10"]
POSITIVE_BAD = ["0", "-1", "-0.0", "nan", "inf", "-inf", "1e400", "1e7", "abc", ""]
NONNEG_BAD = ["-1", "nan", "inf", "-inf", "1e400", "abc", ""]

# (base argv, option, bad values)
NUMBERS: list[tuple[str, list[str], str, list[str]]] = [
    ("plan", PLAN[:3] + PLAN[5:], "--orientations", COUNT_BAD),
    ("plan", PLAN, "--timeout", POSITIVE_BAD),
    ("plan", PLAN, "--link-length", ["0", "-0.1", "nan", "inf", "11", "abc"]),
    ("plan", PLAN, "--link-width", ["0", "-1", "nan", "2", "abc"]),
    ("plan", PLAN, "--max-fold", ["0", "-10", "nan", "181", "1e400", "abc"]),
    ("oplan", [*OPLAN, "--db", "{out}/k.sqlite3"], "--timeout", POSITIVE_BAD),
    ("solve", SOLVE, "--timeout", POSITIVE_BAD),
    ("run", RUN, "--seed", SEED_BAD),
    ("demo", ["demo", "--quiet", "--kb", "memory"], "--seed", SEED_BAD),
    ("soak", SOAK, "--seed", SEED_BAD),
    ("soak", ["soak"], "--episodes", COUNT_BAD),
    ("bench", BENCH, "--runs", COUNT_BAD),
    ("bench", BENCH, "--timeout", POSITIVE_BAD),
    ("bench", BENCH, "--seed", SEED_BAD),
    (
        "perceive",
        PERCEIVE,
        "--tolerance",
        ["0", "-1", "nan", "inf", "181", "abc", "1e-300", "0.05"],
    ),
    ("perceive", PERCEIVE, "--frames", COUNT_BAD),
    (
        "perceive",
        ["perceive", *PERCEIVE[2:]],
        "--camera",
        ["-1", "-5", "64", "nan", "abc", "99999999999999999999"],
    ),
    ("render", RENDER, "--noise", [*NONNEG_BAD, "256"]),
    ("render", RENDER, "--blur", [*NONNEG_BAD, "51"]),
    ("render", RENDER, "--light", [*NONNEG_BAD, "2"]),
    ("render", RENDER, "--seed", SEED_BAD),
    ("pbench", ["perceive-bench", *PBENCH[3:]], "--frames", COUNT_BAD),
    ("pbench", PBENCH, "--seed", SEED_BAD),
    ("obench", OBENCH, "--iterations", COUNT_BAD),
    ("ros", ["ros", "run"], "--speed", POSITIVE_BAD),
    ("ros", ["ros", "run"], "--time-limit", POSITIVE_BAD),
    ("ros", ["ros", "run"], "--ack-timeout", POSITIVE_BAD),
    ("ros", ["ros", "run"], "--camera-hz", ["0", "-1", "nan", "inf", "1001", "abc"]),
    ("ros", ["ros", "run"], "--joint-states-hz", ["0", "-1", "nan", "inf", "51", "abc"]),
    ("ros", ["ros", "run"], "--domain-id", ["-1", "233", "nan", "abc", "1e3"]),
    ("obench", OBENCH[:6] + OBENCH[8:], "--steps", COUNT_BAD),
]
# options whose value also names the object size: given in place of the valid one
LINK_OPTIONS: list[tuple[str, list[str], str, list[str]]] = [
    ("plan", PLAN, "--links", ["0", "-3", "abc", "nan", "1001", "99999999999999999999"]),
    ("bench", BENCH, "--links", ["20..4", "0..3", "4..99999", "a..b", "4,,5", "", "1" + "0" * 300]),
    ("bench", BENCH, "--orientations", ["12..3", "2", "0..5", "x", "3..100000"]),
    ("render", RENDER, "--links", ["0", "51", "-1", "abc"]),
    ("obench", OBENCH, "--links", ["0", "201", "abc"]),
    ("obench", OBENCH, "--orientations", ["2", "361", "abc"]),
]


def _replace(argv: list[str], option: str, value: str) -> list[str]:
    """argv with ``option``'s value replaced (or the option added)."""
    out = list(argv)
    if option in out:
        out[out.index(option) + 1] = value
        return out
    return [*out, option, value]


def _number_cases() -> list[tuple[str, list[str]]]:
    cases = []
    for name, base, option, values in NUMBERS + LINK_OPTIONS:
        for v in values:
            argv = _replace(base, option, v)
            if name == "render":
                argv += ["--out", "{out}/x.png"]
            if name == "bench":
                argv += ["--csv", "{out}/b.csv"]
            cases.append((f"{name}{option}={v[:12]}", argv))
    return cases


ANGLES_BAD = [
    "nan,0,0", "inf,0,0", "0,1e5000,0", "0,1e100000000,0", "0,1e-100000000,0", "0,x,0", "0,,0",
    ",", "0,0", "0,0,0,0", "0," * 1500 + "0", "9" * 70 + ",0,0", "1/0,0,0", "0x10,0,0",
    "45,0,0", "360.5,0,0", "0,90,-45", "1e30,0,0", "--,0,0", "0;90;0",
]  # fmt: skip
LIMITS_BAD = ["-90", "a:b", "j9=0:90", "jx=0:90", "-1e999:90", "nan:nan", "0:1e100000000",
              "j1=-90:90:0", "90:-90", ":"]  # fmt: skip


def _angle_cases() -> list[tuple[str, list[str]]]:
    cases = []
    for v in ANGLES_BAD:
        cases.append((f"plan--init={v[:14]}", _replace(PLAN, "--init", v)))
        cases.append((f"plan--goal={v[:14]}", _replace(PLAN, "--goal", v.replace("nan", "*x"))))
        cases.append((f"oplan--init={v[:14]}", [*_replace(OPLAN, "--init", v), "--db", "{out}/k"]))
    for v in ["0,1e5000", "nan,90", "30", "0,0,90", "x,y", "400,500", "0," * 1200 + "1"]:
        argv = ["plan", "--links", "3", "--angles", v, "--init", "0,0,0", "--goal", "0,0,0"]
        cases.append((f"plan--angles={v[:12]}", argv))
    for v in LIMITS_BAD:
        cases.append((f"plan--limits={v}", [*PLAN, "--limits", v]))
    for v in ["nan,90,90", "0,inf,0", "1e400,0,0", "0,0", "0,1e5000,0", "x,0,0"]:
        argv = [*_replace(RENDER, "--angles", v), "--out", "{out}/x.png"]
        cases.append((f"render--angles={v[:12]}", argv))
    for v in ["nan,0", "0", "0,0,0,0,0", "inf,0", "1e9,0", "0,0,nan"]:
        argv = [*RENDER, "--hand", v, "--out", "{out}/x.png"]
        cases.append((f"render--hand={v}", argv))
    return cases


def _output_cases() -> list[tuple[str, list[str]]]:
    """Outputs: a file where a directory goes, a directory where a file goes, a path under a
    file, a FIFO or device, a wrong image suffix."""
    specs = [
        ("plan--out", [*PLAN, "--out"], "dir"),
        ("plan--picture", [*PLAN, "--picture"], "file"),
        ("solve--out", [*SOLVE, "--out"], "dir"),
        ("run--out", [*RUN, "--out"], "dir"),
        ("run--db", [*RUN[:-4], "--perception", "simulated", "--out", "{out}/r", "--db"], "file"),
        ("demo--out", ["demo", "--quiet", "--kb", "memory", "--out"], "dir"),
        ("soak--out", [*SOAK, "--out"], "file"),
        ("bench--csv", [*BENCH, "--csv"], "file"),
        ("bench--plots", [*BENCH[:-1], "--csv", "{out}/b.csv", "--plots"], "dir"),
        ("bench--markdown", [*BENCH, "--csv", "{out}/b.csv", "--markdown"], "file"),
        ("render--out", [*RENDER, "--out"], "file"),
        ("pbench--csv", [*PBENCH, "--csv"], "file"),
        ("pbench--chart", [*PBENCH, "--chart"], "file"),
        ("oplan--db", [*OPLAN, "--db"], "file"),
        ("obench--db", [*OBENCH, "--db"], "file"),
        ("oexport", ["ontology", "export"], "file"),
    ]
    cases = []
    for name, argv, kind in specs:
        suffix = {"plan--picture": ".png", "render--out": ".png", "pbench--chart": ".png"}
        suffix |= {"bench--csv": ".csv", "pbench--csv": ".csv"}
        sfx = suffix.get(name, "")
        bad = ["{in}/a-file/under" + sfx, "{in}/a-file/deeper/still" + sfx]
        if kind == "dir":
            bad += ["{in}/a-file", "{in}/fifo", "/dev/null", "{in}/plain.png"]
        else:
            bad += ["{in}/a-dir", "{in}/fifo", "/dev/null", "/dev/zero", "{in}/a-dir/"]
        if sfx:
            bad += ["{out}/picture", "{out}/picture.gif", "{out}/pic.txt", "{in}/a-dir.png/x"]
        for i, path in enumerate(bad):
            cases.append((f"{name}#{i}:{path[-16:]}", [*argv, path]))
    return cases


def _input_cases() -> list[tuple[str, list[str]]]:
    """Inputs: missing, a directory, a FIFO, a device, a symlink to /dev/zero, too large, not
    UTF-8, empty, binary garbage."""
    files = ["missing", "a-dir", "fifo", "/dev/zero", "/dev/null", "zero-link", "huge",
             "latin1", "empty", "garbage", "a-dir/"]  # fmt: skip
    cases = []
    for f in files:
        path = f if f.startswith("/") else "{in}/" + f
        cases.append((f"solve-domain:{f}", ["solve", path, PROBLEM]))
        cases.append((f"solve-problem:{f}", ["solve", DOMAIN, path]))
        cases.append((f"run-scenario:{f}", ["run", path + ".yaml", "--quiet"]))
        cases.append((f"run-scenario-raw:{f}", ["run", path, "--quiet"]))
        cases.append(
            (f"perceive-image:{f}", ["perceive", path, "--links", "3", "--orientations", "4"])
        )
        cases.append((f"perceive-object:{f}", ["perceive", "{in}/good.png", "--object", path]))
        cases.append((f"perceive-hom:{f}", [*PERCEIVE, "--homography", path]))
        cases.append((f"oshow:{f}", ["ontology", "show", "--db", path]))
        cases.append((f"resume:{f}", ["run", "--resume", path]))
    for f in ["foreign.sqlite3", "garbage", "empty-db"]:
        for sub in (["show"], ["check"], ["export", "{out}/x.owl"]):
            cases.append((f"ontology-{sub[0]}:{f}", ["ontology", *sub, "--db", "{in}/" + f]))
    for f in ["foreign.sqlite3", "garbage", "latin1"]:
        db = ["--db", "{in}/" + f]
        run = ["run", "paper-fig16", "--quiet", "--perception", "simulated", "--out", "{out}/r"]
        cases.append((f"run-db:{f}", [*run, *db]))
        cases.append((f"oplan-db:{f}", [*OPLAN, *db]))
    for f in ["latin1.csv", "garbage.csv", "other.csv", "a-dir.csv", "fifo.csv"]:
        cases.append((f"bench-csv:{f}", [*BENCH, "--csv", "{in}/" + f]))
    for f in ["scenarios/alias-bomb.yaml", "scenarios/deep.yaml", "nan.json", "bad.json"]:
        cases.append(
            (f"perceive-object:{f}", ["perceive", "{in}/good.png", "--object", "{in}/" + f])
        )
    for r in RUN_DIRS:
        cases.append((f"resume-dir:{r}", ["run", "--resume", "{in}/runs/" + r]))
    cases.append(("perceive-bigpng", ["perceive", "{in}/bomb.png", "--links", "3",
                                      "--orientations", "4"]))  # fmt: skip
    cases.append(("perceive-fakepng", ["perceive", "{in}/plain.png", "--links", "3",
                                       "--orientations", "4"]))  # fmt: skip
    cases.append(("perceive-truncatedpng", ["perceive", "{in}/truncated.png", "--links", "3",
                                            "--orientations", "4"]))  # fmt: skip
    for name in PROBLEM_EDITS:
        cases.append((f"solve-problem:{name}", ["solve", DOMAIN, "{in}/problem-" + name + ".pddl"]))
    return cases


def _usage_cases() -> list[tuple[str, list[str]]]:
    return [
        ("no-command", []),
        ("unknown-command", ["frobnicate"]),
        ("plan-missing", ["plan"]),
        ("plan-both-o", [*PLAN, "--angles", "0,90"]),
        ("plan-bad-frame", [*PLAN, "--frame", "polar"]),
        ("plan-planner", [*PLAN, "--planner", "nosuch"]),
        ("plan-planner-empty", [*PLAN, "--planner", "builtin,,builtin"]),
        ("plan-planner-comma", [*PLAN, "--planner", ","]),
        ("plan-planner-lapkt", [*PLAN, "--planner", "lapkt:nosuch"]),
        ("plan-planner-cmd", [*PLAN, "--planner", "command:"]),
        ("plan-planner-cmd2", [*PLAN, "--planner", "command:x {nosuch}"]),
        (
            "plan-planner-cmd-missing",
            [*PLAN, "--planner", "command:no-such-planner {domain} {problem} {plan}"],
        ),
        (
            "plan-planner-cmd-path",
            [*PLAN, "--planner", "command:/no/such/planner {domain} {problem} {plan}"],
        ),
        ("plan-planner-cmd-brace", [*PLAN, "--planner", "command:sh {domain}} {problem} {plan}"]),
        ("plan-planner-cmd-open", [*PLAN, "--planner", "command:sh {domain} {problem} {plan"]),
        (
            "solve-planner-cmd-missing",
            [*SOLVE, "--planner", "command:no-such-planner {domain} {problem} {plan}"],
        ),
        ("solve-missing", ["solve", DOMAIN]),
        ("run-nothing", ["run"]),
        ("run-both", ["run", "paper-fig16", "--resume", "{in}/a-dir"]),
        ("run-unknown", ["run", "no-such-scenario"]),
        ("run-resume-seed", ["run", "--resume", "{in}/a-dir", "--seed", "3"]),
        ("run-db-memory", [*RUN, "--out", "{out}/r", "--db", "{out}/k.sqlite3"]),
        ("run-kb", [*RUN, "--kb", "telepathy"]),
        ("bench-formulation", [*BENCH, "--formulations", "polar", "--csv", "{out}/b.csv"]),
        ("bench-planners", [*BENCH, "--planners", "nosuch", "--csv", "{out}/b.csv"]),
        ("bench-planners-empty", [*BENCH, "--planners", "a,,b", "--csv", "{out}/b.csv"]),
        ("perceive-none", ["perceive", "--links", "3", "--orientations", "4"]),
        ("perceive-both", [*PERCEIVE, "--camera", "0"]),
        ("perceive-no-object", ["perceive", "{in}/good.png"]),
        ("perceive-object-and-links", [*PERCEIVE, "--object", "{in}/object.yaml"]),
        ("perceive-dictionary", [*PERCEIVE, "--dictionary", "DICT_NOSUCH"]),
        ("perceive-image-frame-camera", ["perceive", "--camera", "63", "--image-frame"]),
        ("render-no-out", RENDER),
        ("pbench-sweeps", [*PBENCH[:3], "--sweeps", "nosuch"]),
        ("pbench-sweeps-empty", [*PBENCH[:3], "--sweeps", ","]),
        ("ontology-none", ["ontology"]),
        ("ontology-check-nothing", ["ontology", "check"]),
        (
            "ontology-check-perceived",
            ["ontology", "check", "--links", "3", "--orientations", "4", "--perceived", "j1"],
        ),
        ("ontology-show-missing", ["ontology", "show", "--db", "{out}/none.sqlite3"]),
        ("obench-db-exists", [*OBENCH, "--db", "{in}/empty"]),
    ]


def cases() -> list[tuple[str, list[str]]]:
    """Every bad-input case."""
    scen = [
        (f"scenario:{n}", ["run", "{in}/scenarios/" + n + ".yaml", "--quiet"]) for n in SCENARIOS
    ]
    all_cases = (
        _number_cases() + _angle_cases() + _output_cases() + _input_cases() + scen + _usage_cases()
    )
    seen: dict[str, int] = {}
    out = []
    for name, argv in all_cases:
        seen[name] = seen.get(name, 0) + 1
        out.append((name if seen[name] == 1 else f"{name}~{seen[name]}", argv))
    return out
