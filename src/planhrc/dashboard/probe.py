"""A headless viewer of the event stream that checks its numbering (load benchmark, tests)."""

from __future__ import annotations

import asyncio
import json
import time
from dataclasses import dataclass, field
from urllib.parse import urlsplit


@dataclass
class ViewerReport:
    """What one viewer received: trace events by number, decisions, ticks, gaps in the numbering."""

    events: int = 0
    decisions: int = 0
    ticks: int = 0
    last_seq: int = 0
    gaps: list[tuple[int, int]] = field(default_factory=list)
    duplicates: int = 0
    error: str | None = None

    @property
    def lost(self) -> int:
        """Events missing from the numbering."""
        return sum(b - a - 1 for a, b in self.gaps)


async def watch(url: str, seconds: float, stop_at_seq: int | None = None) -> ViewerReport:
    """Read ``/api/events`` of the dashboard at ``url`` for a while (loopback only)."""
    parts = urlsplit(url)
    host, port = parts.hostname or "127.0.0.1", parts.port or 80
    report = ViewerReport()
    deadline = time.monotonic() + seconds
    try:
        reader, writer = await asyncio.open_connection(host, port)
    except OSError as exc:
        report.error = f"cannot connect: {exc}"
        return report
    writer.write(
        f"GET /api/events HTTP/1.1\r\nHost: {host}:{port}\r\nAccept: text/event-stream\r\n\r\n".encode()
    )
    await writer.drain()
    try:
        head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), seconds)
        if b" 200 " not in head.split(b"\r\n", 1)[0]:
            report.error = head.split(b"\r\n", 1)[0].decode(errors="replace")
            return report
        chunked = b"transfer-encoding: chunked" in head.lower()
        buffer = b""
        while time.monotonic() < deadline:
            left = deadline - time.monotonic()
            try:
                data = await asyncio.wait_for(_read(reader, chunked), max(0.01, left))
            except TimeoutError:
                break
            if not data:
                break
            buffer += data
            while b"\n\n" in buffer:
                block, buffer = buffer.split(b"\n\n", 1)
                _take(block.decode(), report)
            if stop_at_seq is not None and report.last_seq >= stop_at_seq:
                break
    except (OSError, asyncio.IncompleteReadError) as exc:
        report.error = f"stream broken: {exc}"
    finally:
        writer.close()
    return report


async def _read(reader: asyncio.StreamReader, chunked: bool) -> bytes:
    if not chunked:
        return await reader.read(65536)
    size_line = await reader.readuntil(b"\r\n")
    size = int(size_line.strip().split(b";")[0] or b"0", 16)
    if size == 0:
        return b""
    data = await reader.readexactly(size + 2)
    return data[:-2]


def _take(block: str, report: ViewerReport) -> None:
    kind, data = "message", ""
    for line in block.split("\n"):
        if line.startswith("event: "):
            kind = line[7:]
        elif line.startswith("data: "):
            data += line[6:]
    if not data:
        return
    if kind == "tick":
        report.ticks += 1
        return
    event = json.loads(data)
    seq = int(event["seq"])
    if seq <= report.last_seq:
        report.duplicates += 1
        return
    if seq != report.last_seq + 1:
        report.gaps.append((report.last_seq, seq))
    report.last_seq = seq
    report.events += 1
    report.decisions += event.get("event") == "decision"


async def watch_many(url: str, viewers: int, seconds: float) -> list[ViewerReport]:
    """``viewers`` concurrent viewers for ``seconds``."""
    return list(await asyncio.gather(*(watch(url, seconds) for _ in range(viewers))))


def main(argv: list[str] | None = None) -> int:
    """``python -m planhrc.dashboard.probe URL VIEWERS SECONDS``: one JSON line per viewer."""
    import sys

    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3:
        sys.stderr.write("usage: python -m planhrc.dashboard.probe URL VIEWERS SECONDS\n")
        return 2
    url, viewers, seconds = args[0], int(args[1]), float(args[2])
    if urlsplit(url).hostname not in ("127.0.0.1", "localhost", "::1"):
        sys.stderr.write("the probe only watches a dashboard on this machine (loopback)\n")
        return 2
    for r in asyncio.run(watch_many(url, viewers, seconds)):
        row = {
            "events": r.events,
            "decisions": r.decisions,
            "ticks": r.ticks,
            "last_seq": r.last_seq,
        }
        print(json.dumps({**row, "lost": r.lost, "duplicates": r.duplicates, "error": r.error}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
