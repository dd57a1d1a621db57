"""A headless viser viewer for tests and the load benchmark: a websocket client that counts what
the server streams (bytes, windows, kite-pose frames) without rendering anything.

Wire format of viser 1.1 (viser/infra/_infra.py, public protocol of its own client): each
websocket message is [8 B inner length][8 B compressed length][zstd msgpack][padding][binary
buffers]; the msgpack holds ``{"messages": [...], ...}``, each message a dict with ``"type"``.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import msgspec
import viser
import websockets
import zstandard

KITE_NODE = "/kite"

#: Messages a probe sends: (at_s, message dict) pairs, or a function returning the next batch.
Script = Iterable[tuple[float, dict[str, Any]]] | Callable[[], list[tuple[float, dict[str, Any]]]]


@dataclass
class ProbeStats:
    """What one headless client received. bytes: total payload bytes. windows: websocket
    messages. frames: kite pose updates (SetPositionMessage for /kite). types: count per message
    type. started/ended: time.perf_counter() s. steady_bytes, steady_frames: counted from
    ``warmup`` s after connecting (the initial scene and GUI are sent first)."""

    bytes: int = 0
    windows: int = 0
    frames: int = 0
    types: dict[str, int] = field(default_factory=dict)
    started: float = 0.0
    ended: float = 0.0
    first_frame: float = 0.0
    last_kite_position: tuple[float, float, float] | None = None
    steady_bytes: int = 0
    steady_frames: int = 0
    steady_start: float = 0.0
    texts: set[str] = field(default_factory=set)
    """Every text a person could read in the GUI messages received (labels, hints, options,
    markdown, notifications), when ``collect_texts``."""
    kept: list[dict[str, Any]] = field(default_factory=list)
    """The messages received whose type is one of ``keep`` (decoded dicts, in order)."""

    @property
    def seconds(self) -> float:
        return max(self.ended - self.started, 1e-9)

    @property
    def steady_seconds(self) -> float:
        return max(self.ended - self.steady_start, 1e-9)

    @property
    def bytes_per_s(self) -> float:
        """Steady-state bandwidth, bytes/s."""
        return self.steady_bytes / self.steady_seconds

    @property
    def fps(self) -> float:
        """Steady-state kite frames per second."""
        return self.steady_frames / self.steady_seconds


def decode(raw: bytes, dctx: Any) -> list[dict[str, Any]]:
    """The messages (dicts, with their binary arrays left as placeholders) of one window."""
    n_inner = int.from_bytes(raw[0:8], "little")
    n_comp = int.from_bytes(raw[8:16], "little")
    inner = dctx.decompress(raw[16 : 16 + n_comp], max_output_size=n_inner)
    doc = msgspec.msgpack.decode(inner)
    return list(doc.get("messages", ()))


def camera_message() -> dict[str, Any]:
    """A ViewerCameraMessage: viser counts a websocket as a connected client (GUI, callbacks)
    only after its first camera report."""
    return {
        "type": "ViewerCameraMessage",
        "wxyz": (1.0, 0.0, 0.0, 0.0),
        "position": (-10.0, 0.0, 3.0),
        "fov": 1.0,
        "near": 0.01,
        "far": 1000.0,
        "image_height": 600,
        "image_width": 800,
        "look_at": (10.0, 0.0, 10.0),
        "up_direction": (0.0, 0.0, 1.0),
    }


def drag_message(name: str, phase: str, to: tuple[float, float, float]) -> dict[str, Any]:
    """A SceneNodeDragMessage: the browser dragging scene node ``name`` to ``to`` (m)."""
    return {
        "type": "SceneNodeDragMessage",
        "phase": phase,
        "name": name,
        "instance_index": None,
        "start_position": to,
        "start_screen_pos": (0.5, 0.5),
        "end_position": to,
        "end_screen_pos": (0.5, 0.5),
        "button": "left",
        "modifier": None,
    }


async def watch(
    url: str,
    seconds: float,
    decode_messages: bool = True,
    warmup: float = 1.0,
    viewer: bool = False,
    script: Script = (),
    collect_texts: bool = False,
    keep: Iterable[str] = (),
) -> ProbeStats:
    """Connect to ``url`` (ws://host:port), receive for ``seconds`` s, disconnect.

    viewer: report a camera at once, so the server treats this as a connected browser.
    script: (at_s, message) pairs or a callable returning them (messages as dicts with a
    ``"type"``, e.g. :func:`drag_message`), sent ``at_s`` seconds after connecting; a callable
    is polled whenever nothing is queued and returns the next batch, usually ``[]`` (for
    messages that depend on server state; it must return each batch once). collect_texts: keep
    the GUI's readable texts in ``ProbeStats.texts`` (:func:`gui_texts`). keep: message types
    to keep whole in ``ProbeStats.kept`` (e.g. ``{"ThemeConfigurationMessage"}``).
    """
    st = ProbeStats()
    keep = frozenset(keep)
    dctx = zstandard.ZstdDecompressor()
    proto = websockets.Subprotocol(f"viser-v{viser.__version__}")
    async with websockets.connect(
        url, subprotocols=[proto], max_size=64 * 2**20, open_timeout=10, close_timeout=2
    ) as ws:
        st.started = time.perf_counter()
        deadline = st.started + seconds
        st.steady_start = st.started + min(warmup, 0.5 * seconds)
        if viewer:
            await ws.send(msgspec.msgpack.encode(camera_message()))
        poll = script if callable(script) else None
        queue: list[tuple[float, dict[str, Any]]] = (
            [] if callable(script) else sorted(script, key=lambda x: x[0])
        )
        while True:
            now = time.perf_counter()
            left = deadline - now
            if left <= 0:
                break
            if poll is not None and not queue:
                queue = sorted(poll() or [], key=lambda x: x[0])
            while queue and now - st.started >= queue[0][0]:
                await ws.send(msgspec.msgpack.encode(queue.pop(0)[1]))
            if queue:
                left = min(left, max(queue[0][0] - (now - st.started), 0.0) + 1e-3)
            elif poll is not None:
                left = min(left, 0.05)
            try:
                raw = await asyncio.wait_for(ws.recv(), timeout=left)
            except TimeoutError:
                continue
            assert isinstance(raw, bytes)
            st.bytes += len(raw)
            st.windows += 1
            steady = time.perf_counter() >= st.steady_start
            if steady:
                st.steady_bytes += len(raw)
            if not decode_messages:
                continue
            for m in decode(raw, dctx):
                t = str(m.get("type"))
                st.types[t] = st.types.get(t, 0) + 1
                if collect_texts:
                    st.texts |= gui_texts(m)
                if t in keep:
                    st.kept.append(m)
                if t == "SetPositionMessage" and m.get("name") == KITE_NODE:
                    st.frames += 1
                    st.steady_frames += steady
                    if st.first_frame == 0.0:
                        st.first_frame = time.perf_counter()
                    st.last_kite_position = tuple(m.get("position", ()))
        st.ended = time.perf_counter()
    return st


#: Message fields a person reads (viser 1.1 GUI and notification messages).
TEXT_FIELDS = frozenset(
    {"label", "hint", "content", "options", "title", "body", "placeholder", "_tab_labels", "name"}
)


def gui_texts(message: dict[str, Any]) -> set[str]:
    """The readable texts of one GUI or notification message: the strings under TEXT_FIELDS
    anywhere in it (props, updates), lists' items included."""
    kind = str(message.get("type", ""))
    if not (kind.startswith("Gui") or "Notification" in kind):
        return set()
    out: set[str] = set()

    def walk(v: Any, readable: bool) -> None:
        if isinstance(v, str):
            if readable and v:
                out.add(v)
        elif isinstance(v, dict):
            for k, x in v.items():
                walk(x, readable or k in TEXT_FIELDS)
        elif isinstance(v, list | tuple):
            for x in v:
                walk(x, readable)

    walk({k: v for k, v in message.items() if k != "type"}, False)
    return out


def watch_sync(url: str, seconds: float, warmup: float = 1.0, **kw: Any) -> ProbeStats:
    """:func:`watch` from synchronous code (its own event loop); ``kw`` as for watch."""
    return asyncio.run(watch(url, seconds, warmup=warmup, **kw))
