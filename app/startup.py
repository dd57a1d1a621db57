"""The first start after an install: serve at once, compile the physics beside it.

A fresh checkout's numba kernels take 85–100 s of compiling on a 2-core machine (app/warm.py)
before the sky can step. ``takoage serve`` does not make a new user wait for an address: when
the kernels are not in numba's cache (:func:`needs_compile`), it serves a page at once on the
address it will keep (:class:`Preparing`: what it waits for, how long it usually takes and how
long it has taken, in the browser's language), compiles in warm's own processes (the server's
interpreter stays free to answer), and when they are done it stops that page and starts the app
on the same port; an open page reconnects to it by itself (viser's client retries its socket).
A start with the kernels cached skips all of this (3–4 s to the address).
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from app import warm

#: s the compile took on a fresh clone of this project on a quiet 2-core machine (the sky's
#: step is the longest group: app/warm.py); what the page says to expect.
EXPECTED_S = 90.0
#: s between the page's updates of the time so far.
TICK_S = 1.0
MARKER = "loop._advance-"
"""The index file of the sky's step (physics/sim/loop.py), which numba writes when it is cached."""


def needs_compile(root: Path = warm.PHYSICS) -> bool:
    """Whether the sky's step is not in numba's cache for today's sources: no stamp of them
    (app.warm.clear_stale writes one), a stamp of other sources, or no cached step. With
    NUMBA_CACHE_DIR set the cache is elsewhere and its freshness is its owner's: False."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    stamp = root / "__pycache__" / warm.STAMP
    if not stamp.exists() or stamp.read_text() != warm.digest(root):
        return True
    return not any((root / "sim" / "__pycache__").glob(f"{MARKER}*.nbi"))


class Preparing:
    """The page a browser gets while the physics compiles: a viser server on ``host``:``port``
    (0: any free port; :attr:`port` says which) whose panel says, in each browser's language
    (its Accept-Language, else ``lang``), what it waits for and the seconds so far."""

    def __init__(self, host: str, port: int, lang: str = "en") -> None:
        import viser

        from app.gui import panel
        from app.i18n import Words, pick

        self.server = viser.ViserServer(host=host, port=port, label="takoage 凧揚げ", verbose=False)
        self.port = self.server.get_port()
        from app.scene.ground import sky_image

        self.server.scene.set_background_image(sky_image(), format="png")  # the app's own sky
        self.server.scene.world_axes.visible = False
        self.t0 = time.monotonic()
        self._lock = threading.Lock()
        self._texts: dict[int, tuple[Any, Words]] = {}
        script = panel.page_script()

        @self.server.on_client_connect
        def _(client: Any) -> None:
            panel.send_page_script(client, script)  # the shipped CJK glyphs, as the panel's
            words = Words(pick(None, panel.browser_language(self.server, client), lang))
            client.gui.add_markdown(f"**{words('startup.preparing.title')}**")
            md = client.gui.add_markdown(self._body(words))
            with self._lock:
                self._texts[client.client_id] = (md, words)

        @self.server.on_client_disconnect
        def _(client: Any) -> None:
            with self._lock:
                self._texts.pop(client.client_id, None)

    def _body(self, words: Any) -> str:
        return words(
            "startup.preparing.body",
            expected=EXPECTED_S,
            elapsed=time.monotonic() - self.t0,
        )

    def tick(self) -> None:
        """Update every page's seconds so far."""
        with self._lock:
            texts = list(self._texts.values())
        for md, words in texts:
            md.content = self._body(words)

    def stop(self) -> None:
        self.server.stop()


def serve_while_compiling(
    host: str,
    port: int,
    lang: str,
    on_address: Callable[[str], None],
    compile_: Callable[[], object] = warm.warm,
) -> int:
    """Serve :class:`Preparing` on ``host``:``port`` and tell ``on_address`` its address at once;
    run ``compile_`` (app.warm.warm: its own processes) until it ends; stop the page. Returns the
    port to start the app on (the page's). An error of the compile is raised after the page has
    stopped (a kernel that cannot compile is a bug to see)."""
    page = Preparing(host, port, lang)
    failed: list[BaseException] = []

    def build() -> None:
        try:
            compile_()
        except BaseException as e:  # raised again in the caller's thread
            failed.append(e)

    worker = threading.Thread(target=build, name="takoage-compile", daemon=True)
    worker.start()
    shown = "localhost" if host in ("127.0.0.1", "localhost") else host
    on_address(f"http://{shown}:{page.port}")
    try:
        while worker.is_alive():
            worker.join(TICK_S)
            page.tick()
    finally:
        page.stop()
    if failed:
        raise failed[0]
    return page.port
