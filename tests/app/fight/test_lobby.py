"""The fight's lobby over a real sky (app.world.World stepped in the test's thread, no server):
players get their own kites spread across the field, spectators none, names are checked, a full
sky is said so, leaving takes a launched kite down (never the last), and a player steers only its
own kite — the world's rule, asked with ``by=``."""

from __future__ import annotations

import numpy as np
import pytest

from app.fight.lobby import NAME_MAX, Lobby, LobbyError, check_name
from app.world import LAUNCH_SPACING, MAX_KITES, Settings, World

pytestmark = pytest.mark.timeout(300)

AIKO, KEN, MEI = 11, 12, 13  # client ids, as viser numbers its browsers
ACROSS = np.array([0.0, 3.0, 0.0])  # m: a step across the wind (+X)


@pytest.fixture
def sky() -> World:
    w = World(Settings(wind_speed=6.0))
    w.run_blocks(2)
    return w


def test_each_player_gets_a_kite_of_its_own_spread_across_the_field(sky: World) -> None:
    lobby = Lobby(sky)
    a = lobby.join(AIKO, "  Aiko  ")
    assert a.name == "Aiko" and not a.launched  # the sky's free kite 0 is hers
    assert sky.own_kite(AIKO) == 0
    k = lobby.join(KEN, "Ken")
    assert k.launched and sky.own_kite(KEN) == 1 and sky.n_kites == 2
    m = lobby.join(MEI, "Mei")
    assert sky.own_kite(MEI) == 2
    sky.run_blocks(2)
    launches = np.array([v.launch[:2] for v in sky.snapshot().kites])
    gaps = np.linalg.norm(launches[:, None] - launches[None], axis=-1)
    assert gaps[~np.eye(3, dtype=bool)].min() == pytest.approx(LAUNCH_SPACING)
    assert {p.kite_id for p in lobby.players()} == {v.id for v in sky.snapshot().kites}
    assert lobby.name_of_kite(m.kite_id) == "Mei"
    assert lobby.kite_index(KEN) == 1


def test_a_browser_that_flies_a_kite_already_fights_with_it(sky: World) -> None:
    sky.add_kite("diamond", owner=KEN)  # as the classroom gives kite 0 to its controller
    lobby = Lobby(sky)
    p = lobby.join(KEN, "Ken")
    assert not p.launched and sky.n_kites == 2 and sky.own_kite(KEN) == 1


def test_names_are_trimmed_limited_unique_and_printable(sky: World) -> None:
    lobby = Lobby(sky)
    assert lobby.join(AIKO, " Aiko \t Tanaka ").name == "Aiko Tanaka"
    for bad, why in (
        ("", "Type a name"),
        ("   ", "Type a name"),
        ("x" * (NAME_MAX + 1), f"keep it to {NAME_MAX}"),
        ("Ken\x1b[31m", "control characters"),
        ("Ken\u200b", "control characters"),
        ("aiko TANAKA", "is taken"),
    ):
        with pytest.raises(LobbyError, match=why):
            lobby.join(KEN, bad)
        assert lobby.player(KEN) is None and sky.own_kite(KEN) is None
    assert check_name("x" * NAME_MAX) == "x" * NAME_MAX
    with pytest.raises(LobbyError, match="is taken"):
        check_name("Ken", taken=["KEN"])
    # A player may rename itself (even to its own name) and keeps its kite.
    before = lobby.player(AIKO)
    assert before is not None
    again = lobby.join(AIKO, "Aiko")
    assert again.kite_id == before.kite_id and sky.n_kites == 1


def test_a_full_sky_is_said_so_and_a_spectator_flies_nothing(sky: World) -> None:
    lobby = Lobby(sky)
    for c in range(MAX_KITES):
        lobby.join(100 + c, f"player {c}")
    assert sky.n_kites == MAX_KITES
    with pytest.raises(LobbyError, match=f"The sky is full: {MAX_KITES} kites"):
        lobby.join(KEN, "Ken")
    assert lobby.player(KEN) is None
    assert lobby.watch(KEN) == "You watch the fight."
    assert KEN in lobby.spectators() and sky.own_kite(KEN) is None
    # A player leaves: its place is free again.
    assert "came down" in lobby.leave(103)
    assert sky.n_kites == MAX_KITES - 1
    assert lobby.join(KEN, "Ken").launched and KEN not in lobby.spectators()


def test_leaving_takes_a_launched_kite_down_frees_a_taken_one_and_keeps_the_last(
    sky: World,
) -> None:
    lobby = Lobby(sky)
    lobby.join(AIKO, "Aiko")  # takes kite 0
    lobby.join(KEN, "Ken")  # launches kite 1
    assert "came down" in lobby.watch(KEN)
    assert sky.n_kites == 1 and KEN in lobby.spectators()
    assert lobby.leave(AIKO) == "Kite 0 is free now."
    assert sky.n_kites == 1 and sky.owner(0) is None
    # A launched kite left alone in the sky: it stays, freed.
    lobby.join(KEN, "Ken")  # the free kite 0
    lobby.join(MEI, "Mei")  # launches kite 1
    sky.remove_kite(0)
    assert lobby.forget_missing() == [KEN] and KEN in lobby.spectators()
    assert lobby.leave(MEI) == "Kite 0 is free now."
    assert sky.n_kites == 1 and sky.owner(0) is None
    assert lobby.leave(MEI) == ""  # leaving twice is nothing


def test_a_player_steers_only_its_own_kite(sky: World) -> None:
    """The world's owner rule (World._may_steer) refuses another player's kite for every input a
    browser has; the owner's own go through."""
    lobby = Lobby(sky)
    lobby.join(AIKO, "Aiko")
    lobby.join(KEN, "Ken")
    sky.run_blocks(2)
    a_hand = sky.snapshot().kites[0].hand.copy()
    a_len = sky.kite_settings(0).line_length
    for refused in (
        lambda: sky.set_hand(a_hand + ACROSS, 0, by=KEN),
        lambda: sky.reel(5.0, 0, by=KEN),
        lambda: sky.tug(0, by=KEN),
        lambda: sky.relaunch(0, by=KEN),
        lambda: sky.configure(kite_index=0, by=KEN, line_length=50.0),
    ):
        with pytest.raises(PermissionError):
            refused()
    with pytest.raises(PermissionError):
        sky.reel(5.0, 0, by=MEI)  # a spectator steers nothing
    sky.run_blocks(5)
    np.testing.assert_allclose(sky.snapshot().kites[0].hand, a_hand, atol=1e-9)
    assert sky.kite_settings(0).line_length == a_len
    k_hand = sky.snapshot().kites[1].hand.copy()
    sky.set_hand(k_hand + ACROSS, 1, by=KEN)
    sky.reel(5.0, 1, by=KEN)
    sky.run_blocks(5)
    np.testing.assert_allclose(sky.snapshot().kites[1].hand, k_hand + ACROSS, atol=1e-9)
    assert sky.kite_settings(1).line_length == pytest.approx(35.0)
    np.testing.assert_allclose(sky.snapshot().kites[0].hand, a_hand, atol=1e-9)


def test_a_reserved_kite_is_not_handed_to_a_player(sky: World) -> None:
    """A kite a computer opponent flies (owner None, its own source) is not free to take."""
    lobby = Lobby(sky)
    lobby.reserved[sky.snapshot().kites[0].id] = "computer 1 (easy)"
    p = lobby.join(AIKO, "Aiko")
    assert p.launched and sky.own_kite(AIKO) == 1
    with pytest.raises(LobbyError, match="is taken"):
        lobby.join(KEN, "computer 1 (easy)")
