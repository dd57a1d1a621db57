"""What a class is kept safe from, wired onto a running app: a public address, and codes guessed.

- *Share*: viser's Share button asks viser's relay (share.viser.studio) for a public internet
  address that anyone may open. A class is served on its own network only, so the button is
  hidden (``configure_theme(show_share_button=False)`` in app.gui.panel) and a request that a
  page sends anyway (a forged ``ShareUrlRequest``) is refused here: viser's handler is replaced,
  its ``request_share_url`` does nothing, and the asking browser is told why.
- *Codes guessed*: the classroom's host code and the devices' pairing codes are limited by
  app.lockout; each lock-out is told to the host (the browser that controls the sky), in its
  words (:func:`app.gui.classroom.alarm_note`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from viser import _messages

from app.gui.classroom import alarm_note
from app.gui.notes import notify
from app.lockout import Alarm

if TYPE_CHECKING:
    from app.server import App


def install(app: App) -> list[int]:
    """Refuse share requests on ``app``'s server and tell its host of codes being guessed.
    Returns the list of the client ids whose share requests are refused (it grows)."""
    refused = refuse_share(app)
    app.classroom.alarms.append(lambda alarm: tell_host(app, alarm, device=False))
    if app.devices is not None:
        app.devices.alarms.append(lambda alarm: tell_host(app, alarm, device=True))
    return refused


def refuse_share(app: App) -> list[int]:
    """No public address for ``app``: viser's ShareUrlRequest handler (which opens a tunnel
    through viser's relay) is replaced by one that tells the asking browser it is off. Returns
    the list of the client ids that asked (for tests and logs)."""
    server = app.server
    refused: list[int] = []

    def no_url(verbose: bool = True) -> None:
        return None

    # Whatever path still calls it (viser's own handler, the deprecated share= argument).
    server.request_share_url = no_url  # type: ignore[method-assign]
    ws = server._websock_server
    try:
        ws.unregister_handler(_messages.ShareUrlRequest)  # every handler of it: viser's
    except AssertionError:  # a viser that registers none
        pass

    def asked(client_id: Any, message: Any) -> None:
        refused.append(int(client_id))
        # Off the event loop, as viser runs its own handler: a notification is queued there.
        server._thread_executor.submit(tell_off, app, int(client_id))

    ws.register_handler(_messages.ShareUrlRequest, asked)
    return refused


def tell_off(app: App, client_id: int) -> None:
    """Tell browser ``client_id`` that sharing is off, in its words."""
    t = app.panel.words(client_id)
    client = app.server.get_clients().get(client_id)
    notify(client, t("classroom.share.title"), t("classroom.share.body"), error=True)


def tell_host(app: App, alarm: Alarm, device: bool) -> None:
    """A lock-out of code guessing, told to the browser that controls ``app``'s sky (nobody is
    told while no browser does)."""
    host = app.classroom.controller
    if host is None:
        return
    client = app.server.get_clients().get(host)
    t = app.panel.words(host)
    title, body = alarm_note(alarm, t, lambda cid: app.classroom.name(cid, t), device=device)
    notify(client, title, body, error=True)


__all__ = ["install", "refuse_share", "tell_host", "tell_off"]
