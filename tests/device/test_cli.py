"""``takoage device``'s refusals: each bad flag is named, with exit code 2 (1 for a device that
cannot be opened), and nothing is left running."""

from __future__ import annotations

import sys

import pytest

from app.cli import main


@pytest.mark.parametrize(
    ("argv", "code", "words"),
    [
        (["--drop", "2"], 2, "--drop"),
        (["--reorder", "nan"], 2, "--reorder"),
        (["--delay-ms", "-1"], 2, "--delay-ms"),
        (["--server", "nope:xx"], 2, "the port must be a number"),
        (["--server", "127.0.0.1:70000"], 2, "1..65535"),
        (["--kite", "-5"], 2, "--kite"),
        (["--script", "loop-the-loop"], 2, "unknown sim script"),
        (["--backend", "gamepad", "--script", "tug"], 2, "--script is for the sim backend"),
        (["--backend", "gamepad", "--deadman"], 2, "--deadman is for the omni"),
        (["--backend", "telepathy"], 2, "invalid choice"),
        (["--backend", "gamepad", "--layout", "nope"], 2, "unknown gamepad layout"),
        (["--layout", "xbox360"], 2, "--layout is for the gamepad"),
    ],
)
def test_bad_flags_are_refused_by_name(argv, code, words, capsys) -> None:
    try:
        rc = main(["device", *argv])
    except SystemExit as e:  # argparse's own refusals
        rc = e.code
    assert rc == code
    assert words in capsys.readouterr().err


def test_an_omni_without_openhaptics_says_how_to_install_it(monkeypatch, capsys) -> None:
    # No libHD here (and a real machine without one): the import fails at open, with advice.
    monkeypatch.setitem(sys.modules, "pyOpenHaptics", None)
    rc = main(["device", "--backend", "omni", "--seconds", "0.1"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "OpenHaptics" in err and "pip install" in err
