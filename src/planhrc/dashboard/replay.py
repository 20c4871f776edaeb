"""Traces for replay: the JSONL files under one folder, listed and read without leaving it."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planhrc.dashboard.security import inside
from planhrc.errors import InvalidValueError
from planhrc.execution.trace import check_versions

#: Largest trace the server reads (bytes).
MAX_TRACE_BYTES = 200 * 1024 * 1024


@dataclass(frozen=True)
class TraceFile:
    """A readable trace: its name under the folder, its events (numbered from 1)."""

    name: str
    events: tuple[dict[str, Any], ...]


@dataclass(frozen=True)
class TraceProblem:
    """Why a trace cannot be replayed (HTTP status and message)."""

    message: str
    status: int = 400


def list_traces(root: Path, limit: int = 200) -> list[str]:
    """The ``*.jsonl`` files under ``root`` (relative names, newest first)."""
    base = root.resolve()
    files = [
        p for p in base.rglob("*.jsonl") if p.is_file() and inside(base, str(p.relative_to(base)))
    ]
    files.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    return [str(p.relative_to(base)) for p in files[:limit]]


def load_trace(root: Path, name: str) -> TraceFile | TraceProblem:
    """The trace ``name`` under ``root``; traversal, non-JSONL and bad lines are refused."""
    if not name.endswith(".jsonl"):
        return TraceProblem(f"{name!r} is not a .jsonl trace")
    path = inside(root, name)
    if path is None:
        return TraceProblem(f"no trace {name!r} in the replay folder", 404)
    if path.stat().st_size > MAX_TRACE_BYTES:
        return TraceProblem(f"{name!r} is larger than {MAX_TRACE_BYTES // 2**20} MiB", 413)
    return parse_trace(name, path.read_text(errors="replace"))


def parse_trace(name: str, text: str) -> TraceFile | TraceProblem:
    """Events of a JSONL trace, numbered in file order as the live stream numbers them."""
    events: list[dict[str, Any]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError as exc:
            return TraceProblem(f"{name}: line {number} is not JSON ({exc.msg})")
        if not isinstance(event, dict) or not isinstance(event.get("event"), str):
            return TraceProblem(f"{name}: line {number} is not a trace event")
        events.append({**event, "seq": len(events) + 1})
    if not events:
        return TraceProblem(f"{name}: the trace is empty")
    try:
        check_versions(events, name)  # a trace of a newer planhrc is refused, not misdrawn
    except InvalidValueError as exc:
        return TraceProblem(str(exc))
    return TraceFile(name, tuple(events))
