"""Kite planforms, strip decompositions, mass properties and presets (paper §3.1, §3.7).

A kite's sail is a union of axis-aligned rectangles in the sail frame (x along the span, y up the
centreline, metres). For pitch it is cut into strips of constant height (columns), for roll into
strips of constant width (rows); see docs/conventions.md for frames. Presets are TOML files in
``physics/presets``; :func:`load` validates one into a frozen :class:`KiteParams` whose geometry is
in the body frame (origin at the CG).

Kite file schema (TOML, UTF-8, at most 1 MB). Numbers are TOML integers or floats (never
booleans), finite; ranges are inclusive; the reasons for each bound sit with the constants below.
Unknown keys are refused. Coordinates are in the sail frame (m).

- ``name``: string, 1..100 characters (default: the file name). ``description``, ``notes``: strings.
- ``[sail]`` (required table):
  - ``rectangles``: array of 1..64 rectangles, each ``[x0, y0, x1, y1]`` (m, x1 > x0, y1 > y0) or
    the 4 corners ``[[x, y], ...]`` of an axis-aligned rectangle; every side >= 5 mm; the union's
    bounding box 0.05..25 m in x and in y; one piece (each rectangle shares an edge with or
    overlaps another; overlaps count once).
  - ``areal_density``: kg/m², 0.005..2.
  - ``outline``: optional array of 3..1000 ``[x, y]`` points (m), the rendered outline; each within
    the *reach box* (the rectangles' bounding box grown by max(2 cm, 10 % of the sail's largest
    dimension)). Default: the union's boundary.
- ``[[spar]]`` (optional array of 0..64 tables):
  - ``p0``, ``p1``: ``[x, y]`` m, end points within the reach box, >= 5 mm apart.
  - ``width``, ``thickness``: m, section a (in the sail plane), h (along the normal): 0.0005..0.1.
  - ``density``: kg/m³, 50..3000. ``youngs_modulus``: Pa, 1e8..5e11.
  - ``strength``: Pa, bending strength (modulus of rupture), 1e6..5e9; optional, default 200e6
    (bamboo, published 150–250 MPa).
  - ``bows``: boolean, optional (default false): the spar flexes under the line's pull (eq. 6, at
    large deflection the elastica, ``physics.sail.elastica``). Several spars may bow; a bowing spar
    is a cross spar (p0 and p1 at the same y, within 1 % of its length), whose bow shapes the sail.
  - ``bow_depth``: m, optional: the rest bow a bow-string sets before flight, the depth of the
    spar's centre from the chord joining its tips, 0..0.25 × its length. Or ``bow_string``: m, the
    bow-string's length between the tips (0.834..1 × the spar's length, the chord of the deepest
    bow allowed). At most one of the two;
    either implies ``bows = true`` (and refuses ``bows = false``).
- ``[bridle]`` (required table): ``point``: ``[x, y, z]`` m, the tow point; z < 0 (in front of the
  sail); its distance from the rectangles' bounding box at most 1.5 × the sail's largest dimension.
- ``[[tail]]`` (optional array of 0..8 tables):
  - ``attach``: ``[x, y]`` m within the reach box. ``length``: m, 0.05..50. ``width``: m,
    0.001..1. ``mass_per_length``: kg/m, 1e-5..0.1. ``cd``: 0.01..3 on the planform area.
  - ``segments``: integer 2..200, optional (default 10).
- ``[aero]`` (optional table): ``yaw_damping``: N m s/rad, optional (default 0), 0..I_zz / 5 ms
  (artificial, paper §3.3; the bound keeps the explicit damping from overshooting).
- The whole kite (sail + spars + tails) weighs at most 2000 kg.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from physics.message import Message, of

PRESETS = Path(__file__).parent / "presets"

# Pa, bending strength (modulus of rupture) of split bamboo: published values for air-dried culm
# strips lie in 150–250 MPa; the middle is the default for a spar that does not give its own.
BAMBOO_STRENGTH_PA = 200e6


# ----------------------------------------------------------------------------- strips


def _union_intervals(intervals: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + 1e-12:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def decompose(rects: np.ndarray, axis: int) -> np.ndarray:
    """Cut a union of rectangles into strips.

    rects: (R, 4) m, rows (x0, y0, x1, y1).
    axis: 0 → columns of constant height (pitch strips), cut at every x edge;
          1 → rows of constant width (roll strips), cut at every y edge.
    Returns (S, 4) m strips (x0, y0, x1, y1); adjacent slices with the same cover are merged, so a
    single rectangle gives one strip.
    """
    rects = np.asarray(rects, dtype=float).reshape(-1, 4)
    lo, hi = (0, 2) if axis == 0 else (1, 3)
    olo, ohi = (1, 3) if axis == 0 else (0, 2)
    edges = np.unique(np.concatenate([rects[:, lo], rects[:, hi]]))
    strips: list[list[float]] = []
    prev_cover: list[tuple[float, float]] | None = None
    for a, b in itertools.pairwise(edges):
        mid = 0.5 * (a + b)
        cover = _union_intervals([(r[olo], r[ohi]) for r in rects if r[lo] < mid < r[hi]])
        if not cover:
            prev_cover = None
            continue
        if prev_cover is not None and cover == prev_cover:
            for k in range(len(cover)):
                strips[-1 - k][hi] = b
            continue
        for c0, c1 in cover:
            s = [0.0, 0.0, 0.0, 0.0]
            s[lo], s[hi], s[olo], s[ohi] = a, b, c0, c1
            strips.append(s)
        prev_cover = cover
    return np.array(strips, dtype=float).reshape(-1, 4)


def union_area(rects: np.ndarray) -> float:
    """Area (m²) of a union of rectangles (R, 4), overlaps counted once."""
    s = decompose(rects, 0)
    return float(np.sum((s[:, 2] - s[:, 0]) * (s[:, 3] - s[:, 1])))


# ----------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class Spar:
    """A bamboo spar, a straight rod in the sail plane.

    p0, p1: (2,) m, end points in the sail (later body) frame.
    width: m, section width a (in the sail plane). thickness: m, section height h (bending
    direction, along the normal). density: kg/m³. youngs_modulus: Pa.
    bows: a cross spar that flexes under the line's pull (eq. 6; the elastica at large bow).
    rest_bow: m, the depth a bow-string gives it at rest (0: straight when slack).
    strength: Pa, bending strength (modulus of rupture): the spar breaks where the bending stress
    σ = M·(h/2)/I reaches it. Default: bamboo, 200 MPa (published 150–250 MPa).
    """

    p0: tuple[float, float]
    p1: tuple[float, float]
    width: float
    thickness: float
    density: float
    youngs_modulus: float
    bows: bool = False
    strength: float = BAMBOO_STRENGTH_PA
    rest_bow: float = 0.0

    @property
    def length(self) -> float:
        """m"""
        return math.dist(self.p0, self.p1)

    @property
    def mass(self) -> float:
        """kg"""
        return self.density * self.width * self.thickness * self.length

    @property
    def second_moment(self) -> float:
        """I = a h³ / 12, m⁴ (paper eq. 6)."""
        return self.width * self.thickness**3 / 12.0


@dataclass(frozen=True)
class Tail:
    """A paper streamer hung from the kite.

    attach: (2,) m, attachment point in the body frame (z = 0).
    length: m. width: m. mass_per_length: kg/m. segments: number of springs (≥ 2).
    cd: drag coefficient on the streamer's planform area (a fluttering ribbon; see presets).
    """

    attach: tuple[float, float]
    length: float
    width: float
    mass_per_length: float
    segments: int
    cd: float


@dataclass(frozen=True)
class KiteParams:
    """Static description of one kite, body frame (origin at the CG; docs/conventions.md).

    name: preset name. mass: kg (sail + spars). inertia: (3, 3) kg m² about the CG, body frame.
    rectangles: (R, 4) m planform rectangles (x0, y0, x1, y1).
    pitch_strips, roll_strips: (S, 4) m strips of the two decompositions.
    outline: (P, 2) m render outline polygon (for textures' alpha), body frame.
    area: m², planform area S₀. span: m (x extent). height: m (y extent).
    bridle: (3,) m, tow point (z < 0: in front of the sail).
    tails: tail descriptions. spars: rods. yaw_damping: N m s/rad (artificial, paper §3.3).
    cg_offset: (2,) m, CG position in the sail frame (to draw the kite from sail coordinates).
    bow_span: m, length l of the bowing cross spar. bow_ei: N m², its flexural rigidity E·I
        (inf when no spar bows).
    bow_thickness: m, section height h of the bowing spar, for its bending stress σ = M·(h/2)/I
        (0.0 when no spar bows). bow_strength: Pa, its bending strength (inf when no spar bows).
    notes: provenance of the numbers, from the preset file.
    warnings: what about the design is allowed but likely unintended (an asymmetric kite: it
        flies banked or turns), in words (:func:`asymmetries`).
    """

    name: str
    mass: float
    inertia: np.ndarray
    rectangles: np.ndarray
    pitch_strips: np.ndarray
    roll_strips: np.ndarray
    outline: np.ndarray
    area: float
    span: float
    height: float
    bridle: np.ndarray
    tails: tuple[Tail, ...]
    spars: tuple[Spar, ...]
    yaw_damping: float
    cg_offset: np.ndarray
    bow_span: float
    bow_ei: float
    bow_thickness: float = 0.0
    bow_strength: float = math.inf
    notes: str = field(default="", compare=False)
    warnings: tuple[str, ...] = field(default=(), compare=False)


# ----------------------------------------------------------------------------- mass properties


def plate_inertia(rects: np.ndarray, areal_density: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), centroid (3,) m and inertia (3, 3) kg m² about the centroid of a flat sail.

    rects: (R, 4) m non-overlapping rectangles in the z = 0 plane; areal_density kg/m².
    """
    strips = decompose(rects, 0)
    m_tot = 0.0
    first = np.zeros(3)
    second = np.zeros((3, 3))  # about the origin
    for x0, y0, x1, y1 in strips:
        b, c = x1 - x0, y1 - y0
        m = areal_density * b * c
        r = np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0])
        local = np.diag([m * c * c / 12, m * b * b / 12, m * (b * b + c * c) / 12])
        second += local + m * (r @ r * np.eye(3) - np.outer(r, r))
        first += m * r
        m_tot += m
    cg = first / m_tot
    inertia = second - m_tot * (cg @ cg * np.eye(3) - np.outer(cg, cg))
    return m_tot, cg, inertia


def rod_inertia(spar: Spar) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), centre (3,) m and inertia (3, 3) kg m² about its centre of a thin rod."""
    p0 = np.array([*spar.p0, 0.0])
    p1 = np.array([*spar.p1, 0.0])
    d = (p1 - p0) / spar.length
    m = spar.mass
    inertia = m * spar.length**2 / 12 * (np.eye(3) - np.outer(d, d))
    return m, (p0 + p1) / 2, inertia


def combine(
    parts: list[tuple[float, np.ndarray, np.ndarray]],
) -> tuple[float, np.ndarray, np.ndarray]:
    """Total mass, CG (3,) and inertia (3, 3) about the CG of parts (mass, centre, I_centre)."""
    m_tot = float(sum(p[0] for p in parts))
    cg = np.sum([p[0] * p[1] for p in parts], axis=0) / m_tot
    inertia = np.zeros((3, 3))
    for m, c, i_c in parts:
        r = c - cg
        inertia += i_c + m * (r @ r * np.eye(3) - np.outer(r, r))
    return m_tot, cg, inertia


# ----------------------------------------------------------------------------- loading


class KiteFileError(ValueError):
    """A kite description has a bad or missing value; the message names the field (a
    physics.message.Message: its English words, and the code and values a browser says it from
    in its own language, ``errors.kite.*``)."""


# Plausibility bounds for kite files. Each is wider than any real kite, so a typo (a unit slip, a
# stray exponent) is refused with a message instead of flying a 2e9 m sail. Sources and reasons:
#
# - Sail size: the largest kite flown at Yokaichi was 19 × 20.5 m (1500 kg); the regular
#   100-tatami ōdako is 12 × 13 m and 700 kg (alientimes.org, "Yokaichi Giant Kite Festival";
#   photoguide.jp). 25 m per axis admits it; 5 cm is below any flying toy.
SAIL_EXTENT_M = (0.05, 25.0)
# A rectangle narrower than 5 mm is a drawing slip, not sail cloth.
MIN_RECT_SIDE_M = 0.005
# Decomposition cost grows with R²; the paper's kites need ≤ 5 rectangles.
MAX_RECTANGLES = 64
# Sail cloth: tissue ~10 g/m², washi 20–40 g/m², heavy painted canvas ~0.5 kg/m²; 5 g/m²..2 kg/m².
AREAL_DENSITY_KG_M2 = (0.005, 2.0)
# Spars, tail attachments and the render outline may reach past the rectangles' bounding box: a
# stepped planform cuts the true tips (the diamond's spine ends 55 mm beyond its 0.72 m tall
# rectangles, 7.6 %). Margin: 10 % of the sail's largest dimension, at least 2 cm.
REACH_MARGIN_FRACTION = 0.10
REACH_MARGIN_MIN_M = 0.02
# Spar sections from a 0.5 mm carbon rod to a 10 cm ōdako bamboo pole.
SPAR_SECTION_M = (0.0005, 0.1)
# Balsa ~100–200, bamboo 600–800, carbon 1600, aluminium 2700 kg/m³.
SPAR_DENSITY_KG_M3 = (50.0, 3000.0)
# Young's modulus: wood across the grain ~1 GPa and below, bamboo 15–20 GPa, carbon up to ~300 GPa.
SPAR_YOUNGS_MODULUS_PA = (1e8, 5e11)
# Bending strength (modulus of rupture; bamboo default BAMBOO_STRENGTH_PA above): from soft foam
# ~1 MPa to carbon fibre ~5 GPa.
SPAR_STRENGTH_PA = (1e6, 5e9)
MAX_SPARS = 64  # a kaku-dako frame has 5, a large ōdako lattice a few dozen
# A bow-string bends a rokkaku's cross spars to 8-15 % of their length and a hata's to ~10 %;
# a quarter of the length is past any flown kite. A bow-string may be as short as the chord of
# that deepest bow (0.834 × the spar's length, physics.sail.elastica) and as long as the spar.
BOW_DEPTH_FRACTION = 0.25
# A bowing spar is a cross spar: its ends at the same y within this fraction of its length.
CROSS_SPAR_TOLERANCE = 0.01
# The tow point (bridle knot) sits within a bridle's reach of the sail: its distance from the sail's
# bounding box is at most 1.5 × the sail's largest dimension (real bridles: 0.2–0.5 of the chord).
BRIDLE_REACH_FACTOR = 1.5
# Tails: a rig of more than 8 streamers is a tail-train, not a kite; paper streamers to 50 m
# long, 1 mm..1 m wide, 10 mg/m (tissue ribbon) to 100 g/m (heavy rope tail); drag coefficient
# 0.01..3 (a flat plate broadside is ~2).
MAX_TAILS = 8
TAIL_LENGTH_M = (0.05, 50.0)
TAIL_WIDTH_M = (0.001, 1.0)
TAIL_MASS_PER_LENGTH_KG_M = (1e-5, 0.1)
TAIL_CD = (0.01, 3.0)
TAIL_SEGMENTS = (2, 200)  # springs per tail: ≥ 2 to bend; 200 keeps the step cheap
# aero.yaw_damping is a non-physical knob (paper §3.3) applied explicitly in the step; it must
# not overshoot: with the largest time step the app allows (5 ms), c·dt/I_zz ≤ 1 (explicit
# decay is unstable beyond 2), so c ≤ I_zz / 5 ms. The presets sit at 0.02–0.07 of that.
YAW_DAMPING_TIME_S = 5e-3
# Total mass (sail + spars + tails): the record Yokaichi ōdako above, 1500 kg; 2000 kg allows it.
MAX_KITE_MASS_KG = 2000.0
# Text fields and the file itself: a name shows in the GUI; the presets are ~3 kB.
MAX_NAME_CHARS = 100
MAX_FILE_BYTES = 1_000_000
MAX_OUTLINE_POINTS = 1000


_TOML_TYPES = (  # bool before int: a TOML boolean is a Python int too
    (bool, Message("kite.type.boolean", "boolean")),
    (int, Message("kite.type.integer", "integer")),
    (float, Message("kite.type.float", "float")),
    (str, Message("kite.type.string", "string")),
    (list, Message("kite.type.array", "array")),
    (dict, Message("kite.type.table", "table")),
)


def _toml_type(v: Any) -> str:
    """The TOML name of a value's type, for messages (a Message: said in a browser's words)."""
    return next((name for kind, name in _TOML_TYPES if isinstance(v, kind)), type(v).__name__)


def _show(v: Any) -> str:
    """repr of a value, cut short so a huge array does not flood the message."""
    r = repr(v)
    return r if len(r) <= 80 else r[:77] + "..."


def _finite(v: Any) -> float | None:
    """v as a finite float, or None if it is not a finite number (booleans are not numbers)."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        return None
    try:
        f = float(v)  # a TOML integer is 64-bit, but a dict built in Python may hold 10**400
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _in(v: float, bounds: tuple[float, float], name: str, unit: str) -> float:
    """``v`` if within ``bounds`` (inclusive); KiteFileError naming ``name`` and ``unit`` if not."""
    lo, hi = bounds
    if not lo <= v <= hi:
        raise KiteFileError(
            Message(
                "kite.range",
                "{name} must be within {lo:g}..{hi:g} {unit}, got {got:g}",
                name=name,
                lo=lo,
                hi=hi,
                unit=unit,
                got=v,
            )
        )
    return v


def _num(
    d: dict[str, Any],
    key: str,
    where: str,
    bounds: tuple[float, float],
    unit: str,
    default: float | None = None,
) -> float:
    """d[key] as a finite number within bounds (inclusive); ``default`` if given and absent."""
    name = f"{where}.{key}"
    if key not in d:
        if default is None:
            raise KiteFileError(
                Message("kite.missing", "{name} is missing ({unit})", name=name, unit=unit)
            )
        return default
    f = _finite(d[key])
    if f is None:
        raise KiteFileError(
            Message(
                "kite.number",
                "{name} must be a finite number ({unit}), got {type} {shown}",
                name=name,
                unit=unit,
                type=_toml_type(d[key]),
                shown=_show(d[key]),
            )
        )
    return _in(f, bounds, name, unit)


def _str(d: dict[str, Any], key: str, default: str, max_chars: int | None = None) -> str:
    v = d.get(key, default)
    if not isinstance(v, str):
        raise KiteFileError(
            Message(
                "kite.string",
                "{field} must be a string, got {type} {shown}",
                field=key,
                type=_toml_type(v),
                shown=_show(v),
            )
        )
    if max_chars is not None and not 1 <= len(v) <= max_chars:
        raise KiteFileError(
            Message(
                "kite.string_length",
                "{field} must be 1..{max_chars} characters, got {n}",
                field=key,
                max_chars=max_chars,
                n=len(v),
            )
        )
    return v


def _table(v: Any, where: str) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise KiteFileError(
            Message(
                "kite.table",
                "{where} must be a table, got {type} {shown}",
                where=where,
                type=_toml_type(v),
                shown=_show(v),
            )
        )
    return v


def _tables(v: Any, where: str, max_n: int) -> list[dict[str, Any]]:
    """An array of tables ([[where]]), each checked to be a table."""
    if not isinstance(v, list):
        raise KiteFileError(
            Message(
                "kite.tables",
                "{where} must be an array of tables ([[{where}]]), got {type} {shown}",
                where=where,
                type=_toml_type(v),
                shown=_show(v),
            )
        )
    if len(v) > max_n:
        raise KiteFileError(
            Message(
                "kite.too_many",
                "{where}: at most {max_n} entries, got {n}",
                where=where,
                max_n=max_n,
                n=len(v),
            )
        )
    return [_table(t, f"{where}[{i}]") for i, t in enumerate(v)]


def _point(v: Any, where: str, n: int) -> tuple[float, ...]:
    vals = [_finite(a) for a in v] if isinstance(v, list) and len(v) == n else None
    if vals is None or any(a is None for a in vals):
        raise KiteFileError(
            Message(
                "kite.point",
                "{where} must be an array of {n} finite numbers (m), got {type} {shown}",
                where=where,
                n=n,
                type=_toml_type(v),
                shown=_show(v),
            )
        )
    return tuple(float(a) for a in vals if a is not None)


def _rectangle(v: Any, where: str) -> tuple[float, float, float, float]:
    """[x0, y0, x1, y1] bounds, or a polygon [[x, y], ...] that is an axis-aligned rectangle."""
    if isinstance(v, list) and v and all(isinstance(p, list) for p in v):
        if len(v) != 4:
            raise KiteFileError(
                Message(
                    "kite.corners",
                    "{where} as a polygon must have 4 corners, got {n}",
                    where=where,
                    n=len(v),
                )
            )
        pts = np.array([_point(p, f"{where}[{i}]", 2) for i, p in enumerate(v)])
        xs, ys = np.unique(pts[:, 0]), np.unique(pts[:, 1])
        corners = {(float(x), float(y)) for x in xs for y in ys}
        if len(xs) != 2 or len(ys) != 2 or {tuple(p) for p in pts} != corners:
            raise KiteFileError(
                Message(
                    "kite.not_axis_aligned",
                    "{where} is not an axis-aligned rectangle (a kite sail is a union of "
                    "rectangles parallel to its axes, paper §3.7): {shown}",
                    where=where,
                    shown=_show(v),
                )
            )
        x0, y0, x1, y1 = xs[0], ys[0], xs[1], ys[1]
    else:
        x0, y0, x1, y1 = _point(v, where, 4)
    if not (x1 > x0 and y1 > y0):
        raise KiteFileError(
            Message(
                "kite.rectangle_size",
                "{where} must have x1 > x0 and y1 > y0 (a positive size), got {shown}",
                where=where,
                shown=_show(v),
            )
        )
    if min(x1 - x0, y1 - y0) < MIN_RECT_SIDE_M:
        raise KiteFileError(
            Message(
                "kite.rectangle_side",
                "{where} is {width:g} × {height:g} m; each side must be >= {least:g} m",
                where=where,
                width=x1 - x0,
                height=y1 - y0,
                least=MIN_RECT_SIDE_M,
            )
        )
    return float(x0), float(y0), float(x1), float(y1)


def _check_keys(d: dict[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(str(k) for k in set(d) - allowed)
    if unknown:
        raise KiteFileError(
            Message(
                "kite.unknown_key",
                "unknown key {field} (allowed: {allowed})",
                field=f"{where + '.' if where else ''}{unknown[0]}",
                allowed=", ".join(sorted(allowed)),
            )
        )


def _check_connected(rects: np.ndarray) -> None:
    """Refuse rectangles that form separate islands: a sail is one piece of cloth."""
    tol = 1e-9  # m: edges given with the same decimal coordinates touch
    n = len(rects)
    ox = np.minimum(rects[:, None, 2], rects[None, :, 2]) - np.maximum(
        rects[:, None, 0], rects[None, :, 0]
    )
    oy = np.minimum(rects[:, None, 3], rects[None, :, 3]) - np.maximum(
        rects[:, None, 1], rects[None, :, 1]
    )
    # Touching means sharing an edge segment or overlapping; a corner-to-corner contact is a point.
    touch = (ox >= -tol) & (oy >= -tol) & (np.maximum(ox, oy) > tol)
    seen = {0}
    todo = [0]
    while todo:
        i = todo.pop()
        for j in np.flatnonzero(touch[i]):
            if int(j) not in seen:
                seen.add(int(j))
                todo.append(int(j))
    if len(seen) < n:
        i = min(set(range(n)) - seen)
        members = sorted(seen)
        gaps = np.hypot(np.maximum(-ox[i, members], 0.0), np.maximum(-oy[i, members], 0.0))
        k = members[int(np.argmin(gaps))]
        raise KiteFileError(
            Message(
                "kite.islands",
                "sail.rectangles[{i}] does not touch or overlap the piece holding "
                "sail.rectangles[0] (gap {gap:.3g} m to sail.rectangles[{k}]); "
                "a sail is one piece: each rectangle must share an edge with or overlap another",
                i=i,
                gap=float(gaps.min()),
                k=k,
            )
        )


def _rest_bow(s: dict[str, Any], where: str, length: float) -> float:
    """A spar's rest bow (m) from ``bow_depth`` or ``bow_string`` (0 for neither)."""
    if "bow_depth" in s and "bow_string" in s:
        raise KiteFileError(
            Message(
                "kite.bow_both",
                "{where}: give bow_depth or bow_string, not both (the string's length sets the "
                "depth)",
                where=where,
            )
        )
    if "bow_depth" in s:
        hi = BOW_DEPTH_FRACTION * length
        unit = Message(
            "kite.unit.bow_depth", "m (0..{fraction:g} × length)", fraction=BOW_DEPTH_FRACTION
        )
        return _num(s, "bow_depth", where, (0.0, hi), unit)
    if "bow_string" in s:
        from physics.sail import elastica  # a leaf: numbers only

        deepest = BOW_DEPTH_FRACTION * length
        lo = float(f"{elastica.chord_for_depth(deepest, length) * (1 + 5e-5):.4g}")  # round up
        string = _num(
            s,
            "bow_string",
            where,
            (lo, length),
            Message(
                "kite.unit.bow_string",
                "m (a string shorter than {lo:.4g} m bows the spar past {fraction:g} × its "
                "length; no longer than the spar)",
                lo=lo,
                fraction=BOW_DEPTH_FRACTION,
            ),
        )
        return min(elastica.depth_for_string(string, length), deepest)
    return 0.0


def from_dict(doc: dict[str, Any], name: str = "custom") -> KiteParams:
    """Validate a kite description (the TOML schema in this module's docstring) into KiteParams.

    Raises KiteFileError naming the offending field for a missing key, an unknown key, a value of
    the wrong TOML type or one outside the plausibility bounds (module constants).
    """
    doc = _table(doc, Message("kite.document", "the kite document"))
    _check_keys(doc, {"name", "description", "notes", "sail", "spar", "bridle", "tail", "aero"}, "")
    kite_name = _str(doc, "name", name[:MAX_NAME_CHARS] or "custom", MAX_NAME_CHARS)
    _str(doc, "description", "")
    notes = _str(doc, "notes", "")

    if "sail" not in doc:
        raise KiteFileError(Message("kite.no_sail", "[sail] table is missing"))
    sail = _table(doc["sail"], "sail")
    _check_keys(sail, {"rectangles", "areal_density", "outline"}, "sail")
    rects_in = sail.get("rectangles")
    if not isinstance(rects_in, list) or not rects_in:
        raise KiteFileError(
            Message(
                "kite.no_rectangles",
                "sail.rectangles must be a non-empty array of rectangles [x0, y0, x1, y1] (m), "
                "got {type} {shown}",
                type=_toml_type(rects_in),
                shown=_show(rects_in),
            )
        )
    if len(rects_in) > MAX_RECTANGLES:
        raise KiteFileError(
            Message(
                "kite.too_many_rectangles",
                "sail.rectangles: at most {max_n}, got {n}",
                max_n=MAX_RECTANGLES,
                n=len(rects_in),
            )
        )
    rects = np.array([_rectangle(r, f"sail.rectangles[{i}]") for i, r in enumerate(rects_in)])
    lo = rects[:, :2].min(axis=0)
    hi = rects[:, 2:].max(axis=0)
    for axis, ext in zip("xy", hi - lo, strict=True):
        extent = Message("kite.extent", "sail.rectangles extent in {axis}", axis=axis)
        _in(float(ext), SAIL_EXTENT_M, extent, "m")
    _check_connected(rects)
    size = float(max(hi - lo))  # m, the sail's largest dimension
    margin = max(REACH_MARGIN_MIN_M, REACH_MARGIN_FRACTION * size)

    def within_sail(p: tuple[float, ...], where: str) -> tuple[float, float]:
        if not (
            lo[0] - margin <= p[0] <= hi[0] + margin and lo[1] - margin <= p[1] <= hi[1] + margin
        ):
            raise KiteFileError(
                Message(
                    "kite.off_sail",
                    "{where} = [{x:g}, {y:g}] m is off the sail: it must lie within the "
                    "rectangles' box x {x0:g}..{x1:g}, y {y0:g}..{y1:g} m plus {margin:.3g} m",
                    where=where,
                    x=p[0],
                    y=p[1],
                    x0=lo[0],
                    x1=hi[0],
                    y0=lo[1],
                    y1=hi[1],
                    margin=margin,
                )
            )
        return (p[0], p[1])

    rho_s = _num(sail, "areal_density", "sail", AREAL_DENSITY_KG_M2, "kg/m²")
    sail_m, sail_c, sail_i = plate_inertia(rects, rho_s)

    spars: list[Spar] = []
    for i, s in enumerate(_tables(doc.get("spar", []), "spar", MAX_SPARS)):
        w = f"spar[{i}]"
        _check_keys(
            s,
            {
                "p0",
                "p1",
                "width",
                "thickness",
                "density",
                "youngs_modulus",
                "strength",
                "bows",
                "bow_depth",
                "bow_string",
            },
            w,
        )
        p0 = within_sail(_point(s.get("p0"), f"{w}.p0", 2), f"{w}.p0")
        p1 = within_sail(_point(s.get("p1"), f"{w}.p1", 2), f"{w}.p1")
        if math.dist(p0, p1) < MIN_RECT_SIDE_M:
            raise KiteFileError(
                Message(
                    "kite.spar_short",
                    "{where} is {length:g} m long; a spar must be >= {least:g} m",
                    where=w,
                    length=math.dist(p0, p1),
                    least=MIN_RECT_SIDE_M,
                )
            )
        bows = s.get("bows", False)
        if not isinstance(bows, bool):
            raise KiteFileError(
                Message(
                    "kite.bows_boolean",
                    "{where}.bows must be a boolean (true or false), got {type} {shown}",
                    where=w,
                    type=_toml_type(bows),
                    shown=_show(bows),
                )
            )
        length = math.dist(p0, p1)
        rest = _rest_bow(s, w, length)
        if rest > 0.0 or "bow_depth" in s or "bow_string" in s:
            if "bows" in s and not bows:
                raise KiteFileError(
                    Message(
                        "kite.bow_false",
                        "{where} has a bow-string (bow_depth or bow_string) but bows = false; a "
                        "strung spar bows: drop bows = false",
                        where=w,
                    )
                )
            bows = True
        if bows and abs(p1[1] - p0[1]) > CROSS_SPAR_TOLERANCE * length:
            raise KiteFileError(
                Message(
                    "kite.bow_not_cross",
                    "{where} bows but is not a cross spar (its ends are at y = {y0:g} and {y1:g} "
                    "m): a bowing spar runs across the sail, p0 and p1 at the same y",
                    where=w,
                    y0=p0[1],
                    y1=p1[1],
                )
            )
        spars.append(
            Spar(
                p0,
                p1,
                _num(s, "width", w, SPAR_SECTION_M, "m"),
                _num(s, "thickness", w, SPAR_SECTION_M, "m"),
                _num(s, "density", w, SPAR_DENSITY_KG_M3, "kg/m³"),
                _num(s, "youngs_modulus", w, SPAR_YOUNGS_MODULUS_PA, "Pa"),
                bows,
                _num(s, "strength", w, SPAR_STRENGTH_PA, "Pa", default=BAMBOO_STRENGTH_PA),
                rest,
            )
        )
    bowing = [i for i, s in enumerate(spars) if s.bows]

    mass, cg, inertia = combine([(sail_m, sail_c, sail_i), *(rod_inertia(s) for s in spars)])
    shift = np.array([cg[0], cg[1]])

    def body(p: tuple[float, ...]) -> tuple[float, float]:
        return (float(p[0] - shift[0]), float(p[1] - shift[1]))

    rects_b = rects - np.array([shift[0], shift[1], shift[0], shift[1]])

    if "bridle" not in doc:
        raise KiteFileError(Message("kite.no_bridle", "[bridle] table is missing"))
    bridle = _table(doc["bridle"], "bridle")
    _check_keys(bridle, {"point"}, "bridle")
    bp = _point(bridle.get("point"), "bridle.point", 3)
    if bp[2] >= 0:
        raise KiteFileError(
            Message(
                "kite.bridle_behind",
                "bridle.point z must be < 0 (in front of the sail, docs/conventions.md), got {z}",
                z=bp[2],
            )
        )
    gap = np.maximum(np.maximum(lo - np.array(bp[:2]), np.array(bp[:2]) - hi), 0.0)
    reach = math.hypot(float(gap[0]), float(gap[1]), bp[2])
    if reach > BRIDLE_REACH_FACTOR * size:
        raise KiteFileError(
            Message(
                "kite.bridle_far",
                "bridle.point is {reach:.3g} m from the sail; the tow point must lie within "
                "{factor:g} × the sail's largest dimension ({size:.3g} m) of it",
                reach=reach,
                factor=BRIDLE_REACH_FACTOR,
                size=size,
            )
        )
    bridle_b = np.array([bp[0] - shift[0], bp[1] - shift[1], bp[2]])

    tails: list[Tail] = []
    for i, t in enumerate(_tables(doc.get("tail", []), "tail", MAX_TAILS)):
        w = f"tail[{i}]"
        _check_keys(t, {"attach", "length", "width", "mass_per_length", "segments", "cd"}, w)
        seg = t.get("segments", 10)
        if (
            not isinstance(seg, int)
            or isinstance(seg, bool)
            or not TAIL_SEGMENTS[0] <= seg <= TAIL_SEGMENTS[1]
        ):
            raise KiteFileError(
                Message(
                    "kite.segments",
                    "{where}.segments must be an integer {lo}..{hi}, got {type} {shown}",
                    where=w,
                    lo=TAIL_SEGMENTS[0],
                    hi=TAIL_SEGMENTS[1],
                    type=_toml_type(seg),
                    shown=_show(seg),
                )
            )
        attach = within_sail(_point(t.get("attach"), f"{w}.attach", 2), f"{w}.attach")
        tails.append(
            Tail(
                body(attach),
                _num(t, "length", w, TAIL_LENGTH_M, "m"),
                _num(t, "width", w, TAIL_WIDTH_M, "m"),
                _num(t, "mass_per_length", w, TAIL_MASS_PER_LENGTH_KG_M, "kg/m"),
                seg,
                _num(t, "cd", w, TAIL_CD, Message("kite.unit.cd", "(drag coefficient)")),
            )
        )

    aero = _table(doc.get("aero", {}), "aero")
    _check_keys(aero, {"yaw_damping"}, "aero")
    yaw_damping = _num(aero, "yaw_damping", "aero", (0.0, math.inf), "N m s/rad", default=0.0)
    c_max = float(inertia[2, 2]) / YAW_DAMPING_TIME_S
    if yaw_damping > c_max:
        raise KiteFileError(
            Message(
                "kite.yaw_damping",
                "aero.yaw_damping must be <= {most:.3g} N m s/rad for this kite (I_zz / {ms:g} "
                "ms, so the explicit damping cannot overshoot at the largest time step), got "
                "{got:g}",
                most=c_max,
                ms=YAW_DAMPING_TIME_S * 1e3,
                got=yaw_damping,
            )
        )

    outline_in = sail.get("outline")
    if outline_in is None:
        outline = _union_outline(rects_b)
    else:
        if not isinstance(outline_in, list) or not 3 <= len(outline_in) <= MAX_OUTLINE_POINTS:
            raise KiteFileError(
                Message(
                    "kite.outline",
                    "sail.outline must be an array of 3..{max_n} [x, y] points (m), got {type} "
                    "{shown}",
                    max_n=MAX_OUTLINE_POINTS,
                    type=_toml_type(outline_in),
                    shown=_show(outline_in),
                )
            )
        outline = np.array(
            [
                body(within_sail(_point(p, f"sail.outline[{i}]", 2), f"sail.outline[{i}]"))
                for i, p in enumerate(outline_in)
            ]
        )

    total = mass + sum(t.mass_per_length * t.length for t in tails)
    if total > MAX_KITE_MASS_KG:
        raise KiteFileError(
            Message(
                "kite.too_heavy",
                "kite mass (sail {sail:.3g} kg + spar + tail) is {total:.4g} kg; the bound is "
                "{most:g} kg (the heaviest ōdako flown, 1500 kg): check sail.areal_density, "
                "spar sections and densities, tail mass_per_length",
                sail=sail_m,
                total=total,
                most=MAX_KITE_MASS_KG,
            )
        )

    span = float(hi[0] - lo[0])
    height = float(hi[1] - lo[1])
    bow = spars[bowing[0]] if bowing else None
    centre = 0.5 * float(lo[0] + hi[0])  # m, sail frame: the centreline of the bounding box
    spars_sail = [(s.p0, s.p1) for s in spars]  # still in the sail frame here
    tails_sail = [
        ((float(t.attach[0] + shift[0]), float(t.attach[1] + shift[1])), t.length) for t in tails
    ]
    return KiteParams(
        name=kite_name,
        mass=float(mass),
        inertia=inertia,
        rectangles=rects_b,
        pitch_strips=decompose(rects_b, 0),
        roll_strips=decompose(rects_b, 1),
        outline=outline,
        area=union_area(rects_b),
        span=span,
        height=height,
        bridle=bridle_b,
        tails=tuple(tails),
        spars=tuple(dataclasses.replace(s, p0=body(s.p0), p1=body(s.p1)) for s in spars),
        yaw_damping=yaw_damping,
        cg_offset=shift,
        bow_span=bow.length if bow else span,
        bow_ei=(bow.youngs_modulus * bow.second_moment) if bow else math.inf,
        bow_thickness=bow.thickness if bow else 0.0,
        bow_strength=bow.strength if bow else math.inf,
        notes=notes,
        warnings=asymmetries(rects, centre, bp, spars_sail, tails_sail, span),
    )


#: Fraction of the span (or of the sail area) below which a mirror mismatch is not an asymmetry.
SYMMETRY_TOLERANCE = 0.01


def asymmetries(
    rects: np.ndarray,
    centre: float,
    bridle: tuple[float, ...],
    spars: list[tuple[tuple[float, float], tuple[float, float]]],
    tails: list[tuple[tuple[float, float], float]],
    span: float,
) -> tuple[str, ...]:
    """Warnings (words) for a design that is not mirror-symmetric about its centreline
    x = ``centre`` (m, sail frame): the sail (rectangles (R, 4) m), the bridle point (3,) m, the
    spars ((p0, p1) m pairs) and the tails ((attach, length) m pairs). An asymmetric kite is
    allowed (some fly that way on purpose) but flies banked or turns."""
    out = []
    tol = SYMMETRY_TOLERANCE * span
    mirror = rects.copy()
    mirror[:, 0] = 2 * centre - rects[:, 2]
    mirror[:, 2] = 2 * centre - rects[:, 0]
    area = union_area(rects)
    if union_area(np.vstack([rects, mirror])) - area > SYMMETRY_TOLERANCE * area:
        out.append(
            Message(
                "kite.asymmetric.sail",
                "asymmetric kite: the sail is not mirror-symmetric about its centreline "
                "(x = {centre:.3g} m): it will fly banked or turn",
                centre=centre,
            )
        )
    if abs(bridle[0] - centre) > tol:
        out.append(
            Message(
                "kite.asymmetric.bridle",
                "asymmetric kite: bridle.point x = {x:.3g} m is off the centreline "
                "(x = {centre:.3g} m): it will fly to one side",
                x=bridle[0],
                centre=centre,
            )
        )

    def unmatched(items: list[tuple[np.ndarray, float]]) -> bool:
        left = list(items)
        for p, size in items:
            q = p.copy()
            q[0::2] = 2 * centre - p[0::2]
            hit = [
                i
                for i, (r, sz) in enumerate(left)
                if (np.abs(r - q).max() <= tol or np.abs(r[[2, 3, 0, 1]] - q).max() <= tol)
                and abs(sz - size) <= tol
            ]
            if not hit:
                return True
            left.pop(hit[0])
        return False

    spar_items = [(np.array([*a, *b], dtype=float), 0.0) for a, b in spars]
    if unmatched(spar_items):
        out.append(
            Message(
                "kite.asymmetric.spars",
                "asymmetric kite: the spars are not mirror images about the centreline",
            )
        )
    tail_items = [(np.array([*a, *a], dtype=float), float(n)) for a, n in tails]
    if unmatched(tail_items):
        out.append(
            Message(
                "kite.asymmetric.tails",
                "asymmetric kite: the tails (where they hang, how long) are not mirror images "
                "about the centreline",
            )
        )
    return tuple(out)


def _union_outline(rects: np.ndarray) -> np.ndarray:
    """Boundary polygon (P, 2) of a union of rectangles whose columns are single intervals."""
    cols = decompose(rects, 0)
    upper = []
    for c in cols:
        upper += [(c[0], c[3]), (c[2], c[3])]
    lower = []
    for c in cols[::-1]:
        lower += [(c[2], c[1]), (c[0], c[1])]
    return np.array(upper + lower)


def load(name_or_path: str | Path) -> KiteParams:
    """Load a preset by name (``rectangular``, ``diamond``, ``yakko``) or a TOML file path.

    Raises KiteFileError (a ValueError) naming the file, and the field when the contents are at
    fault, for a missing, unreadable, empty, oversized, non-UTF-8, non-TOML or invalid file.
    """
    p = Path(name_or_path)
    if p.suffix != ".toml":
        p = PRESETS / f"{name_or_path}.toml"
        if not p.exists():
            raise KiteFileError(
                Message(
                    "kite.unknown",
                    "unknown kite {name!r}; presets: {presets} (or give a .toml file)",
                    name=str(name_or_path),
                    presets=", ".join(preset_names()),
                )
            )
    file = str(p)
    try:
        if p.is_dir():
            raise KiteFileError(
                Message(
                    "kite.file.directory",
                    "cannot read kite file {file}: it is a directory",
                    file=file,
                )
            )
        with p.open("rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)  # never slurp a huge file to refuse it
    except OSError as e:
        raise KiteFileError(
            Message(
                "kite.file.unreadable",
                "cannot read kite file {file}: {error}",
                file=file,
                error=str(e.strerror or e),
            )
        ) from e
    if len(data) > MAX_FILE_BYTES:
        raise KiteFileError(
            Message(
                "kite.file.too_big",
                "kite file {file} is larger than {most} bytes; a kite description is a few kB",
                file=file,
                most=MAX_FILE_BYTES,
            )
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise KiteFileError(
            Message(
                "kite.file.not_utf8",
                "kite file {file} is not UTF-8 text (byte 0x{byte:02x} at offset {offset}); a kite "
                "file is TOML, which is UTF-8",
                file=file,
                byte=data[e.start],
                offset=e.start,
            )
        ) from e
    if not text.strip():
        raise KiteFileError(
            Message(
                "kite.file.empty",
                "kite file {file} is empty; it needs at least [sail] and [bridle]",
                file=file,
            )
        )
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise KiteFileError(
            Message(
                "kite.file.not_toml",
                "kite file {file} is not valid TOML: {error}",
                file=file,
                error=str(e),
            )
        ) from e
    except RecursionError as e:  # tomllib recurses on nested arrays and inline tables
        raise KiteFileError(
            Message(
                "kite.file.too_deep",
                "kite file {file} is not valid TOML: nested too deeply",
                file=file,
            )
        ) from e
    try:
        return from_dict(doc, p.stem)
    except KiteFileError as e:
        raise KiteFileError(
            Message("kite.file.field", "kite file {file}: {reason}", file=file, reason=of(e))
        ) from e


def preset_names() -> list[str]:
    """Names of the shipped presets."""
    return sorted(f.stem for f in PRESETS.glob("*.toml"))
