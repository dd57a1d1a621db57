"""Fuzz: every kite file and heightfield a user can hand in is accepted or refused with a message.

A kite document is either loaded into a sane KiteParams (finite mass > 0, positive-definite
inertia, strips covering the area) or refused with a KiteFileError naming the field; a heightfield
is either built or refused with a ValueError. Nothing else may escape: not a TypeError from a
wrong type, not PIL's DecompressionBombError, not a UnicodeDecodeError.

Example counts: ``TAKOAGE_FUZZ_EXAMPLES`` kite documents in all (default 2000, split over the
tests below) and a quarter as many heightfields. Runs are derandomized (reproducible in CI) unless
``TAKOAGE_FUZZ_RANDOM=1``; ``make fuzz`` runs 20× the examples with fresh randomness.
"""

from __future__ import annotations

import datetime as dt
import io
import json
import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from PIL import Image

from physics import shapes, terrain

KITES = int(os.environ.get("TAKOAGE_FUZZ_EXAMPLES", "2000"))
RANDOM = os.environ.get("TAKOAGE_FUZZ_RANDOM", "") == "1"


def _settings(share: float) -> settings:
    """Hypothesis settings for a test that takes ``share`` of the kite-document budget."""
    s = settings(
        max_examples=max(1, round(KITES * share)),
        deadline=None,
        derandomize=not RANDOM,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    # A derandomized run replays the same examples anyway: keep no example database for it.
    return s if RANDOM else settings(s, database=None)


# A refusal must say where: one of the schema's fields, or the file itself.
FIELD = re.compile(
    r"\b(sail|spar|bridle|tail|aero|name|description|notes)\b|kite file|kite mass|unknown key|"
    r"kite document"
)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("kite_fuzz")


# ----------------------------------------------------------------------------- documents


def _r(x: float) -> float:
    return round(x, 4)


def plausible_doc(seed: int) -> dict[str, Any]:
    """A kite document inside the schema's bounds, most of the time (two spars may bow, etc.).

    Drawn from a seeded generator rather than by hypothesis draw by draw: ~40 draws per document
    made generation dominate the run time; hypothesis still chooses the seed and the mutations.
    """
    rng = np.random.default_rng(seed)

    def u(lo: float, hi: float) -> float:
        return round(float(rng.uniform(lo, hi)), 4)

    w, h = u(0.1, 3.0), u(0.1, 3.0)
    rects = [[-w / 2, -h / 2, w / 2, h / 2]]
    for _ in range(rng.integers(0, 4)):
        # Centred inside the first rectangle: it overlaps, so the sail stays one piece.
        cx, cy, rw, rh = u(-w / 2, w / 2), u(-h / 2, h / 2), u(0.02, 2.0), u(0.02, 2.0)
        rects.append([cx - rw / 2, cy - rh / 2, cx + rw / 2, cy + rh / 2])
    x0, y0 = min(r[0] for r in rects), min(r[1] for r in rects)
    x1, y1 = max(r[2] for r in rects), max(r[3] for r in rects)

    def pt() -> list[float]:
        return [u(x0, x1), u(y0, y1)]

    doc: dict[str, Any] = {
        "sail": {"rectangles": rects, "areal_density": u(0.01, 0.5)},
        "bridle": {"point": [*pt(), -u(0.05, 1.0) * max(w, h)]},
    }
    if rng.random() < 0.5:
        doc["name"] = f"kite {seed % 1000}"
    if rng.random() < 0.3:
        doc["notes"] = "sail ñ 45 g/m²\n"
    if rng.random() < 0.3:
        doc["sail"]["outline"] = [pt() for _ in range(rng.integers(3, 7))]
    spars = []
    for _ in range(rng.integers(0, 4)):
        s: dict[str, Any] = {
            "p0": pt(),
            "p1": pt(),
            "width": u(0.001, 0.02),
            "thickness": u(0.001, 0.01),
            "density": u(100.0, 1500.0),
            "youngs_modulus": u(1e9, 1e11),
        }
        if rng.random() < 0.4:
            s["bows"] = bool(rng.random() < 0.5)
        if rng.random() < 0.4:
            s["strength"] = u(1e7, 1e9)
        spars.append(s)
    if spars:
        doc["spar"] = spars
    tails = []
    for _ in range(rng.integers(0, 4)):
        t: dict[str, Any] = {
            "attach": pt(),
            "length": u(0.1, 10.0),
            "width": u(0.005, 0.2),
            "mass_per_length": u(1e-4, 0.01),
            "cd": u(0.05, 1.0),
        }
        if rng.random() < 0.5:
            t["segments"] = int(rng.integers(2, 41))
        tails.append(t)
    if tails:
        doc["tail"] = tails
    if rng.random() < 0.5:
        doc["aero"] = {"yaw_damping": u(0.0, 1e-4)}
    return doc


seeds = st.integers(0, 2**32 - 1)


# TOML-representable replacement values: wrong types, extreme and degenerate numbers.
toml_values = st.one_of(
    st.booleans(),
    st.integers(-(2**63), 2**63 - 1),
    st.sampled_from([0, -1, 1, 2, 8, 9, 200, 201, 10**18]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 1e300, 1e9, -1e9, 0.004, 25.5, 2e9, math.nan]),
    st.text(max_size=8),
    st.dates(),
    st.lists(st.floats(-50, 50), max_size=5),
    st.lists(st.integers(-5, 5), max_size=5),
    st.lists(st.lists(st.floats(-2, 2), min_size=2, max_size=2), max_size=5),
    st.dictionaries(
        st.sampled_from(["point", "x", "rectangles", "length"]), st.integers(), max_size=2
    ),
    st.lists(
        st.dictionaries(st.sampled_from(["p0", "attach", "width"]), st.integers()), max_size=3
    ),
)
# Direct from_dict callers can hand in Python values no TOML file can hold.
python_values = st.one_of(
    toml_values,
    st.none(),
    st.integers(min_value=2**64, max_value=10**400),
    st.tuples(st.floats(), st.floats()),
    st.sets(st.integers(), max_size=3),
    st.complex_numbers(max_magnitude=10),
)

# Each mutation: (which node, operation, value, exponent); applied to the node selected modulo the
# node count, so shrinking moves toward few, early mutations.
OPS = ("replace", "delete", "extra_key", "scale", "negate", "repeat")


def mutations(values: st.SearchStrategy[Any]) -> st.SearchStrategy[list[tuple[Any, ...]]]:
    return st.lists(
        st.tuples(st.integers(0, 10_000), st.sampled_from(OPS), values, st.integers(-15, 15)),
        max_size=3,
    )


def _nodes(v: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [path]
    if isinstance(v, dict):
        for k, x in v.items():
            out += _nodes(x, (*path, k))
    elif isinstance(v, list):
        for i, x in enumerate(v):
            out += _nodes(x, (*path, i))
    return out


def _mutate(doc: dict[str, Any], muts: list[tuple[Any, ...]]) -> dict[str, Any]:
    doc = json.loads(json.dumps(doc))  # deep copy of plain data
    for sel, op, value, exp in muts:
        nodes = _nodes(doc)
        path = nodes[sel % len(nodes)]
        if not path:  # the document itself
            if op == "extra_key":
                doc["wings"] = value
            continue
        parent: Any = doc
        for k in path[:-1]:
            parent = parent[k]
        key = path[-1]
        cur = parent[key]
        if op == "replace":
            parent[key] = value
        elif op == "delete":
            del parent[key]
        elif op == "extra_key" and isinstance(cur, dict):
            cur["colour"] = value
        elif op == "scale" and isinstance(cur, int | float) and not isinstance(cur, bool):
            parent[key] = cur * 10.0**exp
        elif op == "negate" and isinstance(cur, int | float) and not isinstance(cur, bool):
            parent[key] = -cur
        elif op == "repeat" and isinstance(parent, list):
            parent.extend([cur] * (abs(exp) + 1))
    return doc


def _toml(v: Any) -> str:
    """A TOML inline value (the documents here hold only TOML-representable data)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # JSON's escapes are TOML basic-string escapes
    if isinstance(v, dt.date):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"not TOML: {v!r}")


def _dumps(doc: dict[str, Any]) -> str:
    return "".join(f"{json.dumps(k)} = {_toml(v)}\n" for k, v in doc.items())


# ----------------------------------------------------------------------------- oracle


def _check_kite(load: Any) -> shapes.KiteParams | None:
    """Call ``load``; the kite it returns must be sane, and a refusal must name a field."""
    try:
        k = load()
    except shapes.KiteFileError as e:
        msg = str(e)
        inner = re.sub(r"^kite file \S+?(: | )", "", msg)
        m = FIELD.search(inner)
        event(f"refused: {m.group(0) if m else inner[:24]}")
        assert FIELD.search(msg), f"message names no field: {msg!r}"
        assert len(msg) < 2000, "message floods the screen"
        return None
    assert math.isfinite(k.mass) and k.mass > 0
    assert np.all(np.isfinite(k.inertia)) and np.allclose(k.inertia, k.inertia.T)
    assert np.all(np.linalg.eigvalsh(k.inertia) > 0)
    assert k.area > 0 and math.isfinite(k.area)
    for strips in (k.pitch_strips, k.roll_strips):
        covered = float(np.sum((strips[:, 2] - strips[:, 0]) * (strips[:, 3] - strips[:, 1])))
        assert covered == pytest.approx(k.area, rel=1e-9)
    assert k.bridle[2] < 0 and np.all(np.isfinite(k.bridle))
    assert len(k.tails) <= shapes.MAX_TAILS
    assert 0 <= k.yaw_damping <= k.inertia[2, 2] / shapes.YAW_DAMPING_TIME_S
    assert k.bow_ei > 0 and k.bow_strength > 0 and k.bow_thickness >= 0
    assert np.all(np.isfinite(k.outline))
    event("accepted")
    return k


# ----------------------------------------------------------------------------- kite tests


@_settings(0.3)
@given(seed=seeds)
def test_plausible_documents_load(seed):
    doc = plausible_doc(seed)
    # The base documents themselves: nearly all load, and those refused name the field.
    _check_kite(lambda: shapes.from_dict(doc))


@_settings(0.3)
@given(seed=seeds, muts=mutations(python_values))
def test_mutated_documents_are_accepted_or_refused_by_field(seed, muts):
    doc = plausible_doc(seed)
    _check_kite(lambda: shapes.from_dict(_mutate(doc, muts)))


@_settings(0.2)
@given(seed=seeds, muts=mutations(toml_values))
def test_mutated_kite_files_are_accepted_or_refused_by_field(workdir, seed, muts):
    doc = plausible_doc(seed)
    path = workdir / "kite.toml"
    path.write_text(_dumps(_mutate(doc, muts)), encoding="utf-8")
    _check_kite(lambda: shapes.load(path))


_BROKEN = ("truncate", "delete", "insert", "flip", "utf16", "latin1", "nul")


@_settings(0.2)
@given(
    seed=seeds,
    edits=st.lists(
        st.tuples(st.sampled_from(_BROKEN), st.integers(0, 10_000), st.binary(max_size=6)),
        min_size=1,
        max_size=3,
    ),
    raw=st.one_of(st.none(), st.binary(max_size=200)),
)
def test_broken_text_and_raw_bytes_are_refused_by_file(workdir, seed, edits, raw):
    data = _dumps(plausible_doc(seed)).encode("utf-8")
    if raw is not None:
        data = raw
    else:
        for op, pos, junk in edits:
            at = pos % (len(data) + 1)
            if op == "truncate":
                data = data[:at]
            elif op == "delete":
                data = data[:at] + data[at + len(junk) + 1 :]
            elif op == "insert":
                data = data[:at] + junk + data[at:]
            elif op == "flip" and data:
                i = at % len(data)
                data = data[:i] + bytes([data[i] ^ 0x80]) + data[i + 1 :]
            elif op == "utf16":
                data = data.decode("utf-8", "replace").encode("utf-16")
            elif op == "latin1":
                data = data.decode("utf-8", "replace").encode("latin-1", "replace") + b"\xe9"
            elif op == "nul":
                data = data[:at] + b"\x00" + data[at:]
    path = workdir / "broken.toml"
    path.write_bytes(data)
    _check_kite(lambda: shapes.load(path))


# ----------------------------------------------------------------------------- heightfields

HEIGHTFIELDS = max(1, KITES // 4)

extents = st.one_of(
    st.just((-10.0, 40.0, -30.0, 30.0)),
    st.just((-10.0, 40.0, -30.0, 30.0)),
    st.tuples(st.floats(-100, 0), st.floats(0, 100), st.floats(-100, 0), st.floats(0, 100)),
    st.tuples(*[st.floats(allow_nan=True, allow_infinity=True)] * 4),
    st.lists(st.floats(-10, 10), max_size=6).map(tuple),
)
special_heights = st.sampled_from(
    [math.nan, math.inf, -math.inf, -1.0, -1e-12, 1e4, 1e4 + 1, 1e300, 5e-324]
)
hand_heights = st.one_of(
    st.floats(1.0, 100.0), st.sampled_from([1.0, math.nan, math.inf, -1.0, 0.0, 1e-9])
)
# Mostly 2-D grids; sometimes 0-, 1- or 3-D, empty, or a single row.
height_shapes = st.one_of(
    st.tuples(st.integers(2, 12), st.integers(2, 12)),
    hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5),
)


@st.composite
def height_arrays(draw: st.DrawFn) -> np.ndarray:
    """Ground heights 0..2 m, with a few special values (NaN, inf, negative, huge) injected."""
    shape = draw(height_shapes)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    a = rng.uniform(0.0, 2.0, shape)
    if a.size:
        for i, v in draw(st.lists(st.tuples(st.integers(0, 10_000), special_heights), max_size=2)):
            a.flat[i % a.size] = v
    return a


def _check_heightfield(build: Any) -> None:
    try:
        hf = build()
    except ValueError as e:
        assert str(e), "a refusal must say why"
        event(f"refused: {' '.join(str(e).split()[:3])}")
        return
    assert np.all(np.isfinite(hf.heights)) and hf.heights.min() >= 0
    assert 2 <= min(hf.shape) and max(hf.shape) <= terrain.MAX_SAMPLES
    assert hf.height_at(np.zeros(1), np.zeros(1))[0] < hf.hand_height
    x0, x1, y0, y1 = hf.extent
    h = hf.height_at(np.linspace(x0 - 1, x1 + 1, 7), np.linspace(y0 - 1, y1 + 1, 7))
    assert np.all(np.isfinite(h))
    v, f = terrain.mesh(hf)
    assert v.shape == (hf.shape[0] * hf.shape[1], 3) and f.max() < len(v)
    event("accepted")


def _hf_settings(share: float) -> settings:
    s = _settings(0.0)
    return settings(s, max_examples=max(1, round(HEIGHTFIELDS * share)))


@_hf_settings(0.5)
@given(
    heights=height_arrays(),
    extent=extents,
    hand=hand_heights,
)
def test_heightfields_are_built_or_refused(heights, extent, hand):
    _check_heightfield(lambda: terrain.Heightfield(extent, heights, hand_height=hand))


# Grayscale modes (accepted) weighted up against colour, palette, bilevel and float pictures.
_MODES = ("L", "L", "L", "I;16", "I;16", "I;16B", "RGB", "LA", "P", "1", "F")


@st.composite
def png_bytes(draw: st.DrawFn) -> bytes:
    """A small PNG in some mode, sometimes with bytes corrupted afterwards."""
    mode = draw(st.sampled_from(_MODES))
    w, h = draw(st.integers(1, 9)), draw(st.integers(1, 9))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    scale = draw(st.sampled_from([0, 1, 30, 255, 65535]))
    if mode == "I;16":
        im = Image.fromarray((rng.random((h, w)) * scale).astype(np.uint16))
    elif mode == "I;16B":
        im = Image.fromarray((rng.random((h, w)) * scale).astype(">u2"))
    elif mode == "F":
        im = Image.fromarray(rng.random((h, w)).astype(np.float32))
    else:
        im = Image.fromarray((rng.random((h, w)) * min(scale, 255)).astype(np.uint8)).convert(mode)
    buf = io.BytesIO()
    fmt = draw(st.sampled_from(["PNG"] * 8 + ["TIFF", "GIF"]))
    try:
        im.save(buf, format=fmt)
    except (OSError, ValueError, KeyError):
        im.convert("L").save(buf, format="PNG")  # PIL cannot write that mode in that format
    data = buf.getvalue()
    if draw(st.integers(0, 3)) != 3:  # corrupt about a quarter of the files
        return data
    for pos, byte, cut in draw(
        st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 255), st.booleans()), max_size=3)
    ):
        at = pos % len(data)
        data = data[:at] if cut else data[:at] + bytes([byte]) + data[at + 1 :]
        if not data:
            break
    return data


@_hf_settings(0.5)
@given(
    data=png_bytes(),
    extent=extents,
    scale=st.sampled_from([0.0, 1.0, 10.0, 1e5]),
    hand=hand_heights,
)
def test_png_heightmaps_are_loaded_or_refused(workdir, data, extent, scale, hand):
    path = workdir / "map.png"
    path.write_bytes(data)
    _check_heightfield(lambda: terrain.load_png(path, extent, height_scale=scale, hand_height=hand))
