"""``takoage evaluate``: JSON and table output, "cannot fly" as a result, and clear refusals
(exit 1 naming the design file's field, exit 2 naming the flag). Run in-process through the
sub-command's own ``main`` (app/cli.py wires the same ``add_arguments``/``run``)."""

from __future__ import annotations

import argparse
import json
import math

import pytest

from app import jsonout
from app.design import evaluate_cli
from physics import shapes

QUICK = ["--seconds", "9", "--seeds", "1", "--no-envelope"]
BASE = (shapes.PRESETS / "rectangular.toml").read_text()


def _kite(tmp_path, old: str, new: str) -> str:
    assert old in BASE
    p = tmp_path / "kite.toml"
    p.write_text(BASE.replace(old, new))
    return str(p)


def test_json_has_every_figure_with_its_spread(capsys):
    rc = evaluate_cli.main(["rectangular", *QUICK, "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert out["status"] == "ok" and out["kite"] == "rectangular"
    for key in (
        "airborne_fraction",
        "elevation_deg",
        "lift_to_drag",
        "tension_mean_N",
        "tension_peak_N",
        "pull_ratio",
        "alpha_deg",
        "pitch_rms_deg",
        "roll_rms_deg",
        "yaw_rms_deg",
        "lateral_excursion_m",
        "oscillation_hz",
        "gust_recovery_s",
    ):
        s = out["metrics"][key]
        assert set(s) == {"mean", "std", "min", "max"}
        assert key in out["units"]
    # One flight: no spread (null, not NaN: the output is standard JSON).
    assert out["metrics"]["elevation_deg"]["std"] is None
    assert out["min_wind_m_s"] is None and out["envelope"] is None
    assert out["conditions"]["seconds"] == 9.0 and out["wind_model"] == "uniform"


def test_table_names_the_figures_and_the_wind_range(capsys):
    rc = evaluate_cli.main(["rectangular", *QUICK])
    text = capsys.readouterr().out
    assert rc == 0
    for label in ("elevation angle", "L/D", "max/min pull", "gust recovery", "RMS roll"):
        assert label in text
    assert ": ok" in text.splitlines()[0]
    assert "not sought" in text


def test_a_design_that_cannot_fly_is_a_result(capsys, tmp_path):
    # A sail of 1.5 kg/m²: 0.56 kg, more than its best lift carries at 5 m/s; it sinks from
    # the launch and is below 15° before 6 s.
    path = _kite(tmp_path, "areal_density = 0.045", "areal_density = 1.5")
    rc = evaluate_cli.main([path, "--seconds", "15", "--seeds", "1", "--no-envelope", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert out["status"].startswith("cannot fly: at 5 m/s it did not stay up")


def test_a_bad_design_file_is_refused_naming_the_field(capsys, tmp_path):
    path = _kite(tmp_path, "areal_density = 0.045", "areal_density = -1.0")
    assert evaluate_cli.main([path, *QUICK]) == 1
    err = capsys.readouterr().err
    assert "sail.areal_density" in err and "Traceback" not in err
    assert evaluate_cli.main(["no-such-kite", *QUICK]) == 1
    assert "unknown kite 'no-such-kite'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "flags, named",
    [
        (["--seeds", "0"], "--seeds"),
        (["--seeds", "two"], "--seeds"),
        (["--wind", "40"], "wind speed"),
        (["--seconds", "1"], "seconds"),
        (["--gust-intensity", "nan"], "gust intensity"),
        (["--terrain", "moon"], "--terrain"),
        (["--wind-model", "breeze"], "--wind-model"),
    ],
)
def test_a_bad_flag_exits_2_naming_it(capsys, flags, named):
    with pytest.raises(SystemExit) as e:
        evaluate_cli.main(["rectangular", *flags])
    assert e.value.code == 2
    assert named in capsys.readouterr().err


def test_the_sub_command_plugs_into_a_parent_parser():
    ap = argparse.ArgumentParser(prog="takoage")
    sub = ap.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="evaluate", description=evaluate_cli.DESCRIPTION)
    evaluate_cli.add_arguments(ev)
    ev.set_defaults(func=evaluate_cli.run)
    args = ap.parse_args(["evaluate", "diamond", "--wind", "6", "--seed", "7", "--json"])
    assert args.func is evaluate_cli.run
    assert (args.design, args.wind, args.seed, args.seeds) == ("diamond", 6.0, 7, 3)


def test_plain_maps_non_finite_numbers_to_null():
    v = jsonout.plain({"a": math.nan, "b": [math.inf, 1.5], "c": ("x", -math.inf)})
    assert json.loads(json.dumps(v)) == {"a": None, "b": [None, 1.5], "c": ["x", None]}


def test_an_asymmetric_kite_is_evaluated_with_its_warning_on_stderr(capsys, tmp_path):
    # A yakko with its left sleeve 10 cm longer: allowed, but shapes warns (as takoage fly does).
    path = tmp_path / "lopsided.toml"
    yakko = (shapes.PRESETS / "yakko.toml").read_text()
    path.write_text(yakko.replace("[-0.45, 0.45, 0.45, 0.75]", "[-0.55, 0.45, 0.45, 0.75]"))
    assert shapes.load(path).warnings
    rc = evaluate_cli.main([str(path), "--seconds", "6", "--seeds", "1", "--no-envelope"])
    err = capsys.readouterr().err
    assert rc == 0
    assert "takoage evaluate: warning:" in err and "symmetric" in err


def test_fast_flies_the_fast_model_and_says_so(capsys):
    rc = evaluate_cli.main(["rectangular", *QUICK, "--fast", "--json"])
    fast = json.loads(capsys.readouterr().out)
    assert rc == 0 and fast["conditions"]["fast"] is True and fast["status"] == "ok"
    evaluate_cli.main(["rectangular", *QUICK, "--json"])
    full = json.loads(capsys.readouterr().out)
    assert full["conditions"]["fast"] is False
    # The same kite in the same gusts (docs/design.md's "Fast mode" tolerances).
    for key, tol in (("elevation_deg", 1.5), ("alpha_deg", 0.75)):
        assert fast["metrics"][key]["mean"] == pytest.approx(full["metrics"][key]["mean"], abs=tol)
    evaluate_cli.main(["rectangular", *QUICK, "--fast"])
    assert ", fast model: ok" in capsys.readouterr().out.splitlines()[0]
