"""The whole bad-input corpus as real processes: how many end cleanly, how many do not.

    python benchmarks/bad_inputs.py [--jobs 2] [--timeout 60] [--only SUBSTRING]

Each case of ``tests/badinputs.py`` runs as ``python -m planhrc.cli.main ...`` in an empty
directory. Clean: exit code 2, exactly one stderr line, no traceback, nothing written there and
the shared input files unchanged. Prints the counts (tried, clean, exit codes, tracebacks, hangs,
more than one line) and every case that was not clean. The test suite runs the same cases
in-process; this is the console script's view, interpreter exit included.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tests.badfiles import make_inputs, snapshot
from tests.badinputs import cases


def run_case(name: str, argv: list[str], inputs: Path, timeout: float) -> tuple[str, str, str]:
    """(name, verdict, detail) for one case in a fresh directory."""
    with tempfile.TemporaryDirectory(prefix="planhrc-bad-") as tmp:
        work = Path(tmp)
        args = [a.replace("{out}", str(work / "out")).replace("{in}", str(inputs)) for a in argv]
        try:
            res = subprocess.run(
                [sys.executable, "-m", "planhrc.cli.main", *args],
                cwd=work,
                capture_output=True,
                text=True,
                errors="replace",
                timeout=timeout,
            )
        except subprocess.TimeoutExpired:
            return name, "hang", f"still running after {timeout:g} s"
        lines = res.stderr.splitlines()
        if "Traceback" in res.stderr:
            return name, "traceback", res.stderr[-300:]
        if res.returncode != 2:
            return name, f"exit {res.returncode}", (lines or [""])[0][:200]
        if len(lines) != 1:
            return name, "lines", f"{len(lines)} stderr lines"
        if any(work.iterdir()):
            return name, "wrote", ", ".join(p.name for p in work.iterdir())
        return name, "clean", lines[0][:200]


def main() -> None:
    """Run every case and print the counts."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--only", default="", help="run only the cases whose id contains this")
    args = ap.parse_args()
    todo = [(n, a) for n, a in cases() if args.only in n]
    with tempfile.TemporaryDirectory(prefix="planhrc-bad-inputs-") as tmp:
        inputs = Path(tmp)
        make_inputs(inputs)
        before = snapshot(inputs)
        t0 = time.perf_counter()
        with ThreadPoolExecutor(args.jobs) as pool:
            results = list(pool.map(lambda c: run_case(*c, inputs, args.timeout), todo))
        wall = time.perf_counter() - t0
        changed = snapshot(inputs) != before
    counts = Counter(v for _, v, _ in results)
    print(f"tried {len(results)}, clean {counts['clean']}, tracebacks {counts['traceback']}, "
          f"hangs {counts['hang']}, inputs changed: {'yes' if changed else 'no'}; "
          f"{wall:.0f} s with {args.jobs} jobs")  # fmt: skip
    print("verdicts: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    for name, verdict, detail in results:
        if verdict != "clean":
            print(f"  {verdict}: {name}: {detail}")


if __name__ == "__main__":
    main()
