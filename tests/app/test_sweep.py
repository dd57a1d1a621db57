"""``takoage sweep``: the same rows on 1 worker as on 2, a resume that does not redo rows, every
kind of row (ok, cannot fly, refused, error) with the sweep going on, valid PNGs, clear refusals.

One 8-run sweep serves every test: the preset's tow point and one at the sail's foot (which
cannot stay up in a 9 s flight), a sail weight the kite files refuse, and a terrain PNG that is
not an image (the run raises). Two flights of 9 s fly in it. Dask clusters start twice: a
LocalCluster the command starts (``--workers 1``) and one the test starts and hands over by its
address (``--scheduler``, 2 workers).
"""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from PIL import Image

from app.design import sweep_cli
from physics.design import sweep as sw

ROOT = Path(__file__).parents[2]
# One worker for the whole file (an xdist group): under --dist loadgroup each test is handed out
# on its own, and every worker that got one ran the module's sweeps again.
pytestmark = pytest.mark.xdist_group("app/test_sweep")

SWEEP = """
name = "test sweep"
base = "rectangular"

[[parameter]]
path = "bridle.point"
values = [[0.0, 0.14, -0.175], [0.0, -0.34, -0.05]]

[[parameter]]
path = "sail.areal_density"
values = [0.045, 5.0]

[[parameter]]
path = "terrain"
values = ["flat", "bad.png"]

[evaluate]
seconds = 9
seeds = 1
envelope = false

[plot]
metrics = ["elevation_deg", "roll_rms_deg"]
"""


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("sweep")
    (d / "bad.png").write_bytes(b"not a PNG")
    p = d / "sweep.toml"
    p.write_text(SWEEP)
    return p


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "results.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _sweep(sweep_file: Path, out: Path, *flags: str, capsys=None) -> tuple[int, dict]:
    rc = sweep_cli.main([str(sweep_file), "--out", str(out), "--no-progress", "--json", *flags])
    summary = json.loads(capsys.readouterr().out) if capsys is not None and rc == 0 else {}
    return rc, summary


@pytest.fixture(scope="module")
def one_worker(sweep_file) -> Path:
    out = sweep_file.parent / "one"
    assert sweep_cli.main([str(sweep_file), "--out", str(out), "--workers", "1"]) == 0
    return out


def test_every_kind_of_row_is_recorded_and_the_sweep_goes_on(one_worker):
    rows = _rows(one_worker)
    assert [r["run"] for r in rows] == [str(i) for i in range(8)]
    by = {(json.loads(r["bridle.point"])[1], float(r["sail.areal_density"]),
           Path(r["terrain"]).name): r for r in rows}  # fmt: skip
    ok = by[(0.14, 0.045, "flat")]
    assert ok["status"] == "ok" and ok["error"] == ""
    assert 40 < float(ok["elevation_deg"]) < 70
    assert math.isnan(float(ok["elevation_deg_std"]))  # one seed: no spread
    foot = by[(-0.34, 0.045, "flat")]
    assert foot["status"].startswith("cannot fly: at 5 m/s it did not stay up")
    for (_, density, terrain), r in by.items():
        if density == 5.0:  # the kite files' bound, whatever the terrain
            assert r["status"].startswith("refused: sail.areal_density must be within 0.005..2")
        elif terrain == "bad.png":  # the run raises: its error is recorded
            assert r["status"] == "error"
            assert r["error"].startswith("ValueError: cannot read heightmap PNG")
            assert math.isnan(float(r["elevation_deg"]))
    assert {r["seed"] for r in rows} == {"0"}
    info = json.loads((one_worker / "sweep.json").read_text())
    assert info["runs"] == 8 and info["columns"] == list(rows[0])
    assert info["sweep"]["parameters"][0] == {
        "path": "bridle.point",
        "values": [[0.0, 0.14, -0.175], [0.0, -0.34, -0.05]],
    }
    assert info["sweep"]["design"]["name"] == "rectangular"
    assert {"python", "takoage", "numba", "dask", "distributed", "matplotlib"} <= set(
        info["versions"]
    )
    assert info["sessions"][0]["workers"] == 1 and info["sessions"][0]["flown"] == 8


def test_the_plots_are_valid_images(one_worker):
    names = sorted(p.name for p in (one_worker / "plots").glob("*.png"))
    assert names == [
        "map_bridle.point__sail.areal_density.png",
        "map_bridle.point__terrain.png",
        "map_sail.areal_density__terrain.png",
        "metrics_vs_bridle.point.png",
        "metrics_vs_sail.areal_density.png",
        "metrics_vs_terrain.png",
    ]
    for n in names:
        with Image.open(one_worker / "plots" / n) as im:
            im.verify()
            assert im.format == "PNG" and im.size[0] > 200


def test_two_workers_give_the_same_rows_as_one(sweep_file, one_worker, capsys):
    from distributed import LocalCluster

    out = sweep_file.parent / "two"
    quiet: dict[str, Any] = {"dashboard_address": None}  # no dashboard (None: off)
    with LocalCluster(n_workers=2, threads_per_worker=1, **quiet) as cluster:
        rc, summary = _sweep(sweep_file, out, "--scheduler", cluster.scheduler_address,
                             "--no-plots", capsys=capsys)  # fmt: skip
    assert rc == 0
    assert summary["flown"] == 8 and summary["ok"] == 1 and summary["cannot_fly"] == 1
    assert summary["refused"] == 4 and summary["errors"] == 2
    assert (out / "results.csv").read_text() == (one_worker / "results.csv").read_text()
    assert json.loads((out / "sweep.json").read_text())["sessions"][0]["workers"] == 2


def test_ctrl_c_leaves_a_directory_that_resumes_without_redoing_rows(
    sweep_file, one_worker, capsys
):
    # The interrupt must land while rows are left: 1.0 s of the 4.9 s run here (the other rows
    # are refused or fail fast). A loaded machine can wake this poll too late, after the last
    # row: then the sweep ends as it should (rc 0) and the interrupt is tried again afresh.
    for attempt in range(4):
        out = sweep_file.parent / f"interrupted{attempt}"
        cmd = [sys.executable, "-m", "app.design.sweep_cli", str(sweep_file), "--out", str(out)]
        pipe = subprocess.PIPE
        proc = subprocess.Popen(
            [*cmd, "--workers", "0", "--no-progress"], cwd=ROOT, stdout=pipe, stderr=pipe, text=True
        )
        deadline = time.monotonic() + 60
        results = out / "results.csv"
        while time.monotonic() < deadline and proc.poll() is None:
            if results.exists() and len(results.read_text().splitlines()) >= 2:  # a row is in
                break
            time.sleep(0.002)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        if not (proc.returncode == 0 and len(_rows(out)) == 8):
            break
    assert proc.returncode == 130, err
    assert "interrupted" in err and "--resume" in err
    kept = _rows(out)
    assert 1 <= len(kept) < 8
    first = results.read_text()
    # Without --resume the directory is refused, not overwritten.
    assert sweep_cli.main([str(sweep_file), "--out", str(out)]) == 1
    assert "pass --resume" in capsys.readouterr().err
    rc, summary = _sweep(sweep_file, out, "--resume", "--workers", "0", "--no-plots",
                         capsys=capsys)  # fmt: skip
    assert rc == 0
    assert summary["skipped"] == len(kept) and summary["flown"] == 8 - len(kept)
    assert results.read_text().startswith(first)  # the kept rows are as they were
    assert results.read_text() == (one_worker / "results.csv").read_text()
    # A finished sweep resumes to nothing to do.
    rc, summary = _sweep(sweep_file, out, "--resume", "--workers", "0", "--no-plots",
                         capsys=capsys)  # fmt: skip
    assert rc == 0 and summary["flown"] == 0 and summary["skipped"] == 8


def test_a_half_written_row_is_flown_again(sweep_file, one_worker, tmp_path, capsys):
    out = tmp_path / "cut"
    out.mkdir()
    whole = (one_worker / "results.csv").read_text()
    lines = whole.splitlines(keepends=True)
    (out / "results.csv").write_text("".join(lines[:4]) + lines[4][:20])  # rows 0-2, cut 3
    info = json.loads((one_worker / "sweep.json").read_text())
    (out / "sweep.json").write_text(json.dumps(info))
    rc, summary = _sweep(sweep_file, out, "--resume", "--workers", "0", "--no-plots",
                         capsys=capsys)  # fmt: skip
    assert rc == 0 and summary["skipped"] == 3 and summary["flown"] == 5
    assert (out / "results.csv").read_text() == whole


def test_resume_refuses_another_sweep(sweep_file, one_worker, tmp_path, capsys):
    other = tmp_path / "other.toml"
    other.write_text(SWEEP.replace("seconds = 9", "seconds = 10"))
    (tmp_path / "bad.png").write_bytes(b"not a PNG")
    assert sweep_cli.main([str(other), "--out", str(one_worker), "--resume"]) == 1
    assert "holds another sweep" in capsys.readouterr().err


def test_a_bad_sweep_file_is_exit_1_naming_the_field(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text(SWEEP.replace('path = "terrain"', 'path = "tail[9].length"'))
    assert sweep_cli.main([str(p), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "parameter[2].path: tail[9] is out of range: tail has 2 entries" in err
    assert not (tmp_path / "o").exists()
    with pytest.raises(SystemExit) as e:
        sweep_cli.main([str(p), "--out", "o", "--workers", "-1"])
    assert e.value.code == 2
    assert "--workers must be a whole number 0..256" in capsys.readouterr().err


def test_an_out_that_cannot_be_made_is_exit_1_naming_it(sweep_file, tmp_path, capsys):
    (tmp_path / "a file").write_text("")
    for out in (tmp_path / "a file", tmp_path / "a file" / "sub"):
        assert sweep_cli.main([str(sweep_file), "--out", str(out)]) == 1
        err = capsys.readouterr().err
        assert f"--out {out}" in err and "Traceback" not in err, err


def test_the_envelope_and_an_lhs_map_are_plotted(tmp_path):
    # Rows as a sweep with the envelope on writes them (no flights: the plots are the subject).
    spec = sw.from_dict(
        {
            "base": "rectangular",
            "sample": {"method": "lhs", "samples": 6, "seed": 1},
            "parameter": [
                {"path": "tail[*].length", "range": [0.4, 1.6]},
                {"path": "wind", "range": [2.0, 8.0]},
            ],
            "evaluate": {"seconds": 6, "envelope": True},
            "plot": {"metrics": ["elevation_deg", "min_wind_m_s", "max_wind_m_s"]},
        }
    )
    rows = {}
    for r in sw.runs(spec):
        row = dict.fromkeys(sw.columns(spec), math.nan)
        length = r.values["tail[*].length"]
        row |= {"run": r.index, "status": "ok" if length > 0.8 else "cannot fly: no"}
        row |= {"elevation_deg": 50 + 5 * length, "min_wind_m_s": 2.5 - length / 2}
        row |= {"max_wind_m_s": 9.0 - length}
        rows[r.index] = row
    files = sweep_cli.plot(spec, rows, tmp_path)
    assert sorted(p.name for p in files) == [
        "envelope_tail_.length.png",
        "map_tail_.length__wind.png",
        "metrics_vs_tail_.length.png",
        "metrics_vs_wind.png",
    ]
    for p in files:
        with Image.open(p) as im:
            im.verify()


def test_workers_import_the_package():
    # What --scheduler checks on each worker (here in-process): the package's physics import.
    assert sweep_cli._worker_import() == str(ROOT / "physics" / "design")
    assert os.path.isdir(sweep_cli._worker_import())
