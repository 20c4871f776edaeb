"""The event bus: every trace event, numbered, from the loop's thread to every viewer's stream."""

from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Any

#: Seconds between keep-alive comments on an idle stream.
KEEPALIVE_S = 15.0


@dataclass(frozen=True)
class Frame:
    """One server-sent event: a trace event (``seq`` ≥ 1), a live tick (0) or a keep-alive (−1)."""

    seq: int
    text: str

    def encode(self) -> bytes:
        """The ``text/event-stream`` form: trace events carry their number as the event id."""
        if self.seq < 0:
            return b": keep-alive\n\n"
        if self.seq == 0:
            return f"event: tick\ndata: {self.text}\n\n".encode()
        return f"id: {self.seq}\ndata: {self.text}\n\n".encode()


class _Subscription:
    """One viewer's queue; a viewer too slow for its queue catches up from the history."""

    def __init__(self, maxsize: int) -> None:
        self.queue: asyncio.Queue[Frame | None] = asyncio.Queue(maxsize)
        self.lagging = False


class EventBus:
    """Keeps every event (so no viewer misses one) and fans each out once per viewer."""

    # ``publish`` runs on the loop's thread and costs one JSON encoding and one hand-over to the
    # server's event loop, whatever the number of viewers: the fan-out runs on the server's side.

    def __init__(self, max_queue: int = 4096) -> None:
        self._lock = threading.Lock()
        self._events: list[str] = []
        self._subs: set[_Subscription] = set()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._tick: str | None = None
        self._max_queue = max_queue
        self.closed = False

    def attach(self, loop: asyncio.AbstractEventLoop) -> None:
        """Deliver to viewers through this event loop (the web server's)."""
        self._loop = loop

    def __len__(self) -> int:
        return len(self._events)

    def publish(self, event: dict[str, Any]) -> int:
        """Number an event, keep it, and hand it to the viewers; returns its number (a trace sink)."""
        with self._lock:
            seq = len(self._events) + 1
            text = json.dumps({"seq": seq, **event})
            self._events.append(text)
        self._hand_over(Frame(seq, text))
        return seq

    def record(self, event: dict[str, Any]) -> None:
        """``publish`` as a trace sink."""
        self.publish(event)

    def tick(self, data: dict[str, Any]) -> None:
        """A live-only sample (the pose during a motion); viewers get it, the history does not."""
        text = json.dumps(data)
        self._tick = text
        self._hand_over(Frame(0, text))

    def events(self, after: int = 0) -> list[dict[str, Any]]:
        """The events numbered after ``after``, decoded."""
        with self._lock:
            texts = self._events[after:]
        return [json.loads(t) for t in texts]

    def close(self) -> None:
        """End every stream."""
        self.closed = True
        loop = self._loop
        if loop is not None and not loop.is_closed():
            loop.call_soon_threadsafe(self._end_all)

    def _hand_over(self, frame: Frame) -> None:
        loop = self._loop
        if loop is not None and self._subs and not loop.is_closed():
            loop.call_soon_threadsafe(self._fan_out, frame)

    def _fan_out(self, frame: Frame) -> None:
        for sub in list(self._subs):
            if sub.lagging:
                continue
            try:
                sub.queue.put_nowait(frame)
            except asyncio.QueueFull:
                sub.lagging = True
                _drain(sub.queue)
                sub.queue.put_nowait(frame)  # wakes the stream, which then reads the history

    def _end_all(self) -> None:
        for sub in list(self._subs):
            _drain(sub.queue)
            sub.queue.put_nowait(None)

    async def stream(self, after: int = 0) -> AsyncIterator[Frame]:
        """Events numbered after ``after``, then every new one, in order, none twice or missing."""
        async for batch in self.batches(after):
            for frame in batch:
                yield frame

    async def batches(self, after: int = 0) -> AsyncIterator[list[Frame]]:
        """``stream`` in batches: whatever is waiting goes out together (one write per viewer)."""
        sub = _Subscription(self._max_queue)
        with self._lock:
            self._subs.add(sub)
            backlog = self._events[after:]
        last = after
        try:
            first = [Frame(after + i, text) for i, text in enumerate(backlog, start=1)]
            last += len(backlog)
            if self._tick is not None:
                first.append(Frame(0, self._tick))
            if first:
                yield first
            while not self.closed:
                try:
                    item = await asyncio.wait_for(sub.queue.get(), KEEPALIVE_S)
                except TimeoutError:
                    yield [Frame(-1, "")]
                    continue
                items = [item]
                while not sub.queue.empty():
                    items.append(sub.queue.get_nowait())
                batch: list[Frame] = []
                for frame in items:
                    if frame is None:
                        if batch:
                            yield batch
                        return
                    if sub.lagging:
                        sub.lagging = False
                        _drain(sub.queue)
                        with self._lock:
                            missed = self._events[last:]
                        for text in missed:
                            last += 1
                            batch.append(Frame(last, text))
                        break
                    if frame.seq == 0:
                        batch.append(frame)
                    elif frame.seq > last:
                        for text in self._since(last, frame.seq - 1):
                            last += 1
                            batch.append(Frame(last, text))
                        last = frame.seq
                        batch.append(frame)
                if batch:
                    yield batch
        finally:
            self._subs.discard(sub)

    def _since(self, last: int, upto: int) -> list[str]:
        """Events last+1..upto (normally none: the queue already had them in order)."""
        if upto <= last:
            return []
        with self._lock:
            return self._events[last:upto]


def _drain(queue: asyncio.Queue[Frame | None]) -> None:
    while not queue.empty():
        queue.get_nowait()
