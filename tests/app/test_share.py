"""No public address for a class (app.gui.guards): the theme every browser receives hides viser's
Share button, and a share request a page sends anyway is refused on the server (no tunnel to
viser's relay) and the page is told why."""

from __future__ import annotations

from typing import Any

import pytest
from viser import _messages

from app import probe
from app.server import App

pytestmark = pytest.mark.timeout(120)


def test_the_share_button_is_hidden_and_a_share_request_is_refused(app: App) -> None:
    ws = app.server._websock_server
    handlers: list[Any] = ws._incoming_handlers[_messages.ShareUrlRequest]
    assert len(handlers) == 1  # ours alone: viser's, which opens the tunnel, is gone
    stats = probe.watch_sync(
        f"ws://127.0.0.1:{app.port}",
        4.0,
        viewer=True,
        collect_texts=True,
        keep={"ThemeConfigurationMessage"},
        script=[(1.0, {"type": "ShareUrlRequest"})],
    )
    themes = stats.kept
    assert themes, stats.types
    assert all(m["show_share_button"] is False for m in themes), themes
    assert len(app.share_refused) == 1
    assert app.server._share_tunnel is None
    assert app.server.request_share_url() is None  # any other path asks for nothing either
    assert app.server._share_tunnel is None
    assert "Sharing is off" in stats.texts, sorted(stats.texts)[:20]
    assert any("local network only" in x for x in stats.texts)
