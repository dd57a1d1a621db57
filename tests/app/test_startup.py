"""The first start (app/startup.py): the address at once, a page that says what it waits for, the
app on the same port when the compile is done; a start with the kernels cached skips it all."""

from __future__ import annotations

import re
import socket
import threading
from pathlib import Path

import pytest

from app import probe, startup, warm
from app.server import App
from app.world import Settings
from tests.app.conftest import wait_for

pytestmark = pytest.mark.timeout(120)


def _physics(root: Path) -> Path:
    (root / "sim").mkdir(parents=True)
    (root / "sim" / "loop.py").write_text("x = 1\n")
    return root


def test_a_cache_is_wanting_until_the_steps_index_is_there_for_todays_sources(
    tmp_path, monkeypatch
) -> None:
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    root = _physics(tmp_path / "physics")
    assert startup.needs_compile(root)  # a fresh checkout: no stamp
    warm.clear_stale(root)  # stamps today's sources (and drops nothing)
    assert startup.needs_compile(root)  # stamped, but nothing compiled
    cache = root / "sim" / "__pycache__"
    cache.mkdir()
    (cache / "loop._advance-233.py311.nbi").write_bytes(b"")
    assert not startup.needs_compile(root)
    (root / "sim" / "loop.py").write_text("x = 2\n")  # an edit: the stamp no longer matches
    assert startup.needs_compile(root)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert not startup.needs_compile(root)


def _ws(url: str) -> str:
    port = re.search(r":(\d+)$", url)
    assert port, url
    return f"ws://127.0.0.1:{port.group(1)}"


def test_the_page_comes_at_once_says_what_it_waits_for_and_the_app_takes_its_port() -> None:
    release = threading.Event()
    compiled: list[bool] = []

    def compile_() -> None:  # the real one takes 85-100 s: held until the page is seen
        release.wait(60)
        compiled.append(True)

    addresses: list[str] = []
    done: dict[str, int] = {}

    def serve() -> None:
        done["port"] = startup.serve_while_compiling(
            "127.0.0.1", 0, "ja", addresses.append, compile_
        )

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    try:
        assert wait_for(lambda: bool(addresses), 20.0)  # before any compile has ended
        assert not compiled
        kinds = {"GuiMarkdownMessage", "GuiUpdateMessage"}  # the panel's text and its updates
        stats = probe.watch_sync(_ws(addresses[0]), 2.5, warmup=0.5, viewer=True, keep=kinds)
        said = " ".join(str(m) for m in stats.kept)
        assert "シミュレーションの用意をしています" in said, said
        assert "90 秒ほど" in said and "いま" in said  # how long it takes, and so far
    finally:
        release.set()
        th.join(30)
    assert compiled and "port" in done
    a = App(Settings(), port=done["port"]).start()  # the page's port is free again
    try:
        assert a.port == done["port"]
        assert a.url == addresses[0]
    finally:
        a.stop()


def test_a_compile_that_fails_is_raised_after_the_page_has_stopped() -> None:
    addresses: list[str] = []

    def broken() -> None:
        raise RuntimeError("a kernel that does not compile")

    with pytest.raises(RuntimeError, match="does not compile"):
        startup.serve_while_compiling("127.0.0.1", 0, "en", addresses.append, broken)
    port = int(addresses[0].rsplit(":", 1)[1])
    with socket.socket() as s:  # nothing holds the port
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))


def test_the_page_speaks_english_too() -> None:
    from app.i18n import text

    body = text("en", "startup.preparing.body", expected=90.0, elapsed=12.4)
    assert "about 90 s (12 s so far)" in body
    assert text("en", "startup.preparing.title") == "Getting the simulation ready"
