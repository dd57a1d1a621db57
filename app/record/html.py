"""A replay as one HTML file that plays in a browser with no server and no network.

viser 1.1 does the hard part: a ``StateSerializer`` (``ViserServer.get_scene_serializer()``)
records the scene messages a server sends, with ``insert_sleep`` between frames, and
``StateSerializer.as_html()`` writes viser's own single-file client build
(viser/client/build/index.html: its JavaScript, CSS and zstd WebAssembly inlined) with the
recording inlined as base64 (``window.__VISER_EMBED_DATA__``). That client then plays it back
itself — a play/pause button, the time, a scrub bar and a speed menu (0.5× … 8×), looping —
and the viewer may orbit and zoom. Nothing is fetched: it opens from a file:// address.

A serializer records what a *server* sends, so :func:`replay_html` draws the clip on a private
viser server of its own (127.0.0.1, any free port, no browser ever connects; stopped before it
returns) with the app's own :class:`app.scene.KiteScene`: the file shows the same painted kites,
lines, tails, hand markers, ground and sky as the app, not a look-alike. The live server is never
touched: its browsers see nothing of a save.

Added to viser's page: the page title and a small caption (the shipped CJK glyph subset inlined
for it, so a Japanese caption reads on a machine without a CJK font). The camera starts framing
the clip's kites (every position they reach in it, app.camera's default view pulled back as far
as that needs).
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import math
import threading
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from app.record.replay import Clip

FONT = Path(__file__).resolve().parents[2] / "assets" / "fonts" / "takoage-cjk.otf"
"""The shipped CJK glyph subset (the one app.gui.panel.FONT sends to every browser)."""
FIT_FOV = 0.8
"""Share of the camera's field of view the clip's kites may fill at the start (the rest a
margin)."""
_QUIET = threading.Lock()  # one private server at a time: its start and stop print to stdout


def _quiet() -> contextlib.AbstractContextManager[Any]:
    """viser prints a banner (its address) when a server starts and a line when it stops; a
    teacher's terminal must not show the address of a private server that lives a second."""
    return contextlib.redirect_stdout(io.StringIO())


def fit_camera(clip: Clip, fov_deg: float, aspect: float) -> tuple[np.ndarray, np.ndarray]:
    """(position (3,), look_at (3,)) m: app.camera's default framing of the clip's middle
    frame, pulled back along its view until every kite position of the clip is within
    FIT_FOV of the vertical (or, in a tall view, horizontal) field of view of ``fov_deg`` deg
    at ``aspect`` (width / height), and kept 1 m above the ground."""
    from app import camera

    snap = clip.frames[len(clip.frames) // 2].snapshot()
    mode = "All kites" if len(snap.kites) > 1 else camera.DEFAULT
    pos, look = camera.pose(mode, snap, 0, fov_deg, aspect)
    pts = np.array([k.vector("pos") for f in clip.frames for k in f.kites], dtype=float)
    half = 0.5 * math.radians(fov_deg) * FIT_FOV
    if aspect < 1.0:  # a tall view: the horizontal field of view is the narrower
        half = math.atan(math.tan(half) * aspect)
    back = pos - look
    dist = float(np.linalg.norm(back))
    if dist > 1e-9 and len(pts):
        reach = float(np.linalg.norm(pts - look, axis=1).max())
        need = reach / math.tan(half)
        if need > dist:
            pos = look + back * (need / dist)
    pos[2] = max(float(pos[2]), 1.0)
    return pos, look


def _caption_html(title: str, caption: str) -> str:
    """The page's <style> and caption <div> (the CJK subset inlined when the caption needs it)."""
    wide = any(ord(c) >= 0x3000 for c in title + caption)
    font = ""
    if wide:
        try:
            data = base64.b64encode(FONT.read_bytes()).decode("ascii")
            font = (
                "@font-face{font-family:'takoage-cjk';src:url(data:font/otf;base64,"
                + data
                + ") format('opentype');unicode-range:U+3000-FFEF;}"
            )
        except OSError:  # no subset shipped: the machine's own CJK font, if any
            font = ""
    style = (
        "<style>"
        + font
        + "#takoage-caption{position:fixed;top:0.6em;right:0.8em;z-index:3;max-width:28em;"
        "padding:0.45em 0.7em;border-radius:0.3em;background:rgba(255,255,255,0.88);"
        "color:#222;font:14px/1.35 'takoage-cjk',system-ui,sans-serif;pointer-events:none}"
        "#takoage-caption b{display:block;font-size:15px}</style>"
    )
    return (
        style
        + '<div id="takoage-caption"><b>'
        + html.escape(title)
        + "</b>"
        + html.escape(caption)
        + "</div>"
    )


def page(viser_html: str, title: str, caption: str) -> str:
    """viser's single-file page ``viser_html`` with ``title`` as its <title> and a caption box
    (title in bold, then ``caption``) over the view's top right corner."""
    out = viser_html
    start, end = out.find("<title>"), out.find("</title>")
    if 0 <= start < end:
        out = out[: start + len("<title>")] + html.escape(title) + out[end:]
    at = out.rfind("</body>")
    extra = _caption_html(title, caption)
    return out[:at] + extra + out[at:] if at >= 0 else out + extra


def replay_html(
    clip: Clip,
    title: str,
    caption: str,
    paintings: Mapping[int, tuple[np.ndarray, str]] | None = None,
    terrain: tuple[str, Any, float] | None = None,
    words: Any = None,
    name_of: Callable[[int], str] | None = None,
) -> str:
    """The clip as one self-contained HTML page (module docstring).

    paintings: kite id -> (RGB (H, W, 3) uint8, design name) each kite wears (as in the app);
    a kite without one wears what app.scene gives it. terrain: (name, physics.terrain.Heightfield
    or None, heading deg) as app.scene.KiteScene.set_terrain takes it (None: flat ground).
    title, caption: the page's title and the caption's text. words: the app.i18n.Words of the
    kites' labels (app.scene's default if None); name_of: client id -> the name a label gives
    the browser that flew a kite (app.gui.classroom.Classroom.name; "browser N" if None).
    """
    import viser

    from app import camera
    from app.scene import KiteScene

    paintings = dict(paintings or {})
    with _QUIET:
        with _quiet():
            server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        try:
            first = clip.frames[0]
            scene = KiteScene(server, first.snapshot())
            if words is not None:
                scene.t = words
            if name_of is not None:
                scene.name_of = name_of
            scene.update(first.snapshot())  # its labels in those words
            if terrain is not None:
                scene.set_terrain(*terrain)
            painted: set[int] = set()

            def paint(frame_kites: tuple[Any, ...]) -> None:
                for k in frame_kites:
                    if k.id in paintings and k.id not in painted:
                        painted.add(k.id)
                        rgb, name = paintings[k.id]
                        scene.set_painting(rgb, name, k.index)

            paint(first.kites)
            pos, look = fit_camera(clip, camera.FOV_DEG, camera.ASPECT)
            ic = server.initial_camera
            ic.up = (0.0, 0.0, 1.0)
            ic.position = tuple(float(v) for v in pos)
            ic.look_at = tuple(float(v) for v in look)
            recording = server.get_scene_serializer()
            prev = first.t
            for i, frame in enumerate(clip.frames[1:], start=1):
                recording.insert_sleep(max(frame.t - prev, 0.0))
                prev = frame.t
                scene.update(frame.snapshot(i))
                paint(frame.kites)
            # The last frame stays up for one frame's time before the loop starts again.
            step = clip.duration / max(len(clip.frames) - 1, 1)
            recording.insert_sleep(step if step > 0 else 0.05)
            out = recording.as_html()
        finally:
            with _quiet():
                server.stop()
    return page(out, title, caption)
