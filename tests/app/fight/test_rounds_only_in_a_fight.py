"""A physics lesson on a plain server (no ``--fight``) hears nothing of fight rounds: stepped past
a round's time limit on the scoreboard's own clock (the snapshots' simulated time), it announces
nothing; once someone joins the fight, rounds run and end, and a ``--fight`` server runs them
from the start (app.gui.fight.FightPanel)."""

from __future__ import annotations

import dataclasses
from typing import Any

import pytest

from app.fight import scoring
from app.gui import fight as fight_gui
from app.server import App
from tests.app.conftest import connect_browsers

pytestmark = pytest.mark.timeout(120)


class Frames:
    """The app's frames fed to its fight by hand, on a simulated clock that only goes on: the
    app's publishing thread is stopped, so only these frames reach the scoreboard."""

    def __init__(self, app: App) -> None:
        app._stop.set()
        app._nudged.set()
        if app._thread is not None:
            app._thread.join(10.0)
            app._thread = None
        self.app = app
        self.t = app.world.snapshot().t

    def step(self, seconds: float = scoring.ROUND_SECONDS + 20.0) -> None:
        """Frames every 2 s of simulated time for ``seconds`` s (the sky's newest snapshot,
        timed on)."""
        for _ in range(int(seconds / 2.0)):
            self.t += 2.0
            snap = dataclasses.replace(self.app.world.snapshot(), t=self.t)
            self.app.panel.fight.on_frame(snap)


@pytest.fixture
def heard(monkeypatch: Any) -> list[tuple[str, str]]:
    """Every fight notification shown to any browser (title, body)."""
    out: list[tuple[str, str]] = []

    def note(client: Any, title: str, body: str, error: bool = False) -> None:
        out.append((title, body))

    monkeypatch.setattr(fight_gui, "notify", note)
    return out


def test_a_plain_server_never_announces_a_round(app: App, heard: list[tuple[str, str]]) -> None:
    (host,) = connect_browsers(app, 1)
    app.world.add_kite()  # two kites whose lines could touch: a lesson, not a fight
    frames = Frames(app)
    frames.step()
    fight = app.panel.fight
    assert heard == []
    assert not fight.on and fight.board.round == 1 and not fight.board.over
    assert not fight.board.begun  # its clock never ran
    # Someone joins the fight: a round runs from then, and ends at its time limit.
    fight.join(host, "Aiko")
    assert fight.on
    frames.step(scoring.ROUND_SECONDS - 10.0)
    assert heard == [] and not fight.board.over
    frames.step(20.0)
    assert [title for title, _ in heard] == ["Fight"]
    assert heard[0][1].startswith("Round 1 over: "), heard
    # The player goes back to watching: the next round does not run without a fight.
    fight.new_round(host)
    fight.watch(host)
    heard.clear()
    frames.step()
    assert heard == [] and not fight.on


def test_a_fight_server_runs_rounds_from_the_start(heard: list[tuple[str, str]]) -> None:
    app = App(host="127.0.0.1", port=0, fps=30.0, fight=True).start()
    try:
        connect_browsers(app, 1)
        frames = Frames(app)
        assert app.panel.fight.on
        frames.step()
        assert any(body.startswith("Round 1 over: ") for _, body in heard), heard
    finally:
        app.stop()


def test_a_fight_that_starts_again_starts_a_fresh_round(
    app: App, heard: list[tuple[str, str]]
) -> None:
    (host,) = connect_browsers(app, 1)
    frames = Frames(app)
    fight = app.panel.fight
    fight.join(host, "Aiko")
    frames.step(100.0)
    fight.watch(host)  # the fight stops for a while: a lesson goes on
    frames.step(300.0)
    fight.join(host, "Aiko")
    frames.step(100.0)  # the time without a fight was no round's: this one has 80 s left
    assert heard == [] and fight.board.round == 2 and not fight.board.over
    assert fight.board.time_left() == pytest.approx(scoring.ROUND_SECONDS - 100.0, abs=2.5)
    frames.step(100.0)
    assert [body for _, body in heard if body.startswith("Round 2 over")], heard
