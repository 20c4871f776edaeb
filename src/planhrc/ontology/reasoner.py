"""Consistency by the DL reasoner HermiT (through owlready2's bundled jar), with explanations.

HermiT decides whether the TBox and ABox are consistent; it says nothing about why. The ABox is
then searched for the two violations a perception can cause — a joint with more than one
orientation (eq. 9: HasOrientation has exactly one arg2) and an orientation outside O (the
closure of O, eq. 10–11) — and HermiT is run again without those assertions to confirm that
they are the cause. The reasoner runs on a serialised copy: the knowledge base is not touched.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import owlready2 as ow

from planhrc.errors import ExternalToolError
from planhrc.model.orientations import format_angle, to_angle
from planhrc.planning.process import Exit, run_process

_Triple = tuple[int, int, Any]
#: A short-lived JVM: client compiler and serial GC start HermiT about twice as fast.
_JVM_FLAGS = ("-Xmx1000M", "-XX:TieredStopAtLevel=1", "-XX:+UseSerialGC", "-Xshare:auto")
HERMIT_TIMEOUT_S = 120.0


@dataclass(frozen=True)
class Violation:
    """One cause of inconsistency, in words, and the assertions that make it."""

    message: str
    triples: tuple[_Triple, ...] = field(repr=False, default=())
    subjects: tuple[int, ...] = field(repr=False, default=())


@dataclass(frozen=True)
class Consistency:
    """The reasoner's verdict, the violations found, and whether retracting them was confirmed."""

    consistent: bool
    seconds: float
    violations: tuple[Violation, ...] = ()
    confirmed: bool = False
    output: str = ""

    def explain(self) -> str:
        """A paragraph for a user."""
        if self.consistent:
            return f"consistent (HermiT, {self.seconds:.2f} s)"
        lines = [f"inconsistent (HermiT, {self.seconds:.2f} s):"]
        lines += [f"  - {v.message}" for v in self.violations]
        if not self.violations:
            lines.append("  - no perceived-state violation found; HermiT said: " + self.output)
        elif self.confirmed:
            lines.append(
                "  HermiT finds the ontology consistent once these assertions are retracted."
            )
        return "\n".join(lines)


def run_hermit(world: Any, keep: Callable[[int, int, Any], bool] | None = None) -> tuple[bool, str]:
    """HermiT's consistency check (``-k``) of the world's triples; ``keep`` filters triples."""
    world.graph.commit()
    imports = world._abbreviate("http://www.w3.org/2002/07/owl#imports")
    fd, name = tempfile.mkstemp(suffix=".nt")
    try:
        with os.fdopen(fd, "wb") as tmp:
            world.save(
                tmp,
                format="ntriples",
                filter=lambda g, s, p, o, d: p != imports and (keep is None or keep(s, p, o)),
            )
        return hermit_file(name)
    finally:
        os.unlink(name)


def hermit_file(
    path: str | os.PathLike[str], timeout_s: float = HERMIT_TIMEOUT_S
) -> tuple[bool, str]:
    """HermiT (and its OWL API parser, the one Protégé uses) on an ontology file."""
    hermit = os.path.join(os.path.dirname(ow.__file__), "hermit")
    cmd = [ow.JAVA_EXE, *_JVM_FLAGS, "-cp", f"{hermit}:{hermit}/HermiT.jar"]
    cmd += ["org.semanticweb.HermiT.cli.CommandLine", "-k", "-I", f"file://{os.path.abspath(path)}"]
    try:
        proc = run_process(cmd, cwd=Path(tempfile.gettempdir()), timeout_s=timeout_s)
    except ExternalToolError as exc:
        raise ExternalToolError(f"java is needed to run HermiT: {exc}") from None
    if proc.exit is Exit.TIMEOUT:
        raise ExternalToolError(f"HermiT did not finish within {timeout_s:g} s")
    text = (proc.stdout + proc.stderr).strip()
    first = text.splitlines()[0] if text else ""
    if proc.exit is Exit.EXITED and proc.returncode == 0:
        return True, first
    if "Inconsistent" in text:
        return False, first
    raise ExternalToolError(
        f"HermiT failed ({proc.exit.value}, code {proc.returncode}): {text[-500:]}"
    )


def _angle(ind: Any) -> str:
    if ind.degrees is not None:
        return format_angle(to_angle(ind.degrees)) + "°"
    return str(ind.name)


def violations(abox: Any, allowed: set[str], perceived: list[Any], values: str) -> list[Violation]:
    """The perceived state's assertions that contradict eq. 9 or the closure of O."""
    arg2 = abox.world._abbreviate("http://planhrc.org/ontology/tbox#arg2")
    out: list[Violation] = []
    for fact in perceived:
        (joint,) = fact.arg1
        orients = list(fact.arg2)
        outside = [o for o in orients if o.name not in allowed]
        for o in outside:
            out.append(
                Violation(
                    f"{joint.name} is perceived at {_angle(o)}, which is not an allowed "
                    f"orientation: O = {values} (eq. 10-11)",
                    ((fact.storid, arg2, o.storid),),
                    (o.storid,),
                )
            )
        inside = [o for o in orients if o.name in allowed]
        if len(inside) > 1:
            angles = " and ".join(_angle(o) for o in inside)
            out.append(
                Violation(
                    f"{joint.name} is perceived in {len(inside)} orientations at once ({angles}); "
                    "HasOrientation allows exactly one orientation per joint (eq. 9)",
                    tuple((fact.storid, arg2, o.storid) for o in inside[1:]),
                )
            )
    return out


def check_consistency(
    world: Any, abox: Any, allowed: set[str], perceived: list[Any], values: str
) -> Consistency:
    """HermiT's verdict on the whole knowledge base, explained and confirmed when inconsistent."""
    t0 = time.perf_counter()
    ok, output = run_hermit(world)
    if ok:
        return Consistency(True, time.perf_counter() - t0, output=output)
    found = violations(abox, allowed, perceived, values)
    retract = {t for v in found for t in v.triples}
    gone = {s for v in found for s in v.subjects}
    confirmed = False
    if retract:
        confirmed, _ = run_hermit(
            world, lambda s, p, o: (s, p, o) not in retract and s not in gone and o not in gone
        )
    return Consistency(False, time.perf_counter() - t0, tuple(found), confirmed, output)
