"""Kite planforms, strip decompositions, mass properties and presets (paper §3.1, §3.7).

A kite's sail is a union of axis-aligned rectangles in the sail frame (x along the span, y up the
centreline, metres). For pitch it is cut into strips of constant height (columns), for roll into
strips of constant width (rows); see docs/conventions.md for frames. Presets are TOML files in
``physics/presets``; :func:`load` validates one into a frozen :class:`KiteParams` whose geometry is
in the body frame (origin at the CG).
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

PRESETS = Path(__file__).parent / "presets"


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
    bows: this is the cross spar whose bending the paper's eq. (6) describes.
    strength: Pa, bending strength (modulus of rupture; bamboo 150–250 MPa).
    """

    p0: tuple[float, float]
    p1: tuple[float, float]
    width: float
    thickness: float
    density: float
    youngs_modulus: float
    bows: bool = False
    strength: float = 200e6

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
    bow_span: m, length l of the bowing cross spar. bow_ei: N m², its flexural rigidity E·I.
    notes: provenance of the numbers, from the preset file.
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
    notes: str = field(default="", compare=False)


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
    """A kite description has a bad or missing value; the message names the field."""


def _num(d: dict[str, Any], key: str, where: str, positive: bool = True) -> float:
    if key not in d:
        raise KiteFileError(f"{where}.{key} is missing")
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise KiteFileError(f"{where}.{key} must be a finite number, got {v!r}")
    if positive and v <= 0:
        raise KiteFileError(f"{where}.{key} must be > 0, got {v!r}")
    return float(v)


def _point(v: Any, where: str, n: int) -> tuple[float, ...]:
    if (
        not isinstance(v, list)
        or len(v) != n
        or not all(isinstance(a, int | float) and not isinstance(a, bool) for a in v)
        or not all(math.isfinite(a) for a in v)
    ):
        raise KiteFileError(f"{where} must be a list of {n} finite numbers, got {v!r}")
    return tuple(float(a) for a in v)


def _rectangle(v: Any, where: str) -> tuple[float, float, float, float]:
    """[x0, y0, x1, y1] bounds, or a polygon [[x, y], ...] that is an axis-aligned rectangle."""
    if isinstance(v, list) and v and all(isinstance(p, list) for p in v):
        pts = np.array([_point(p, f"{where}[{i}]", 2) for i, p in enumerate(v)])
        xs, ys = np.unique(pts[:, 0]), np.unique(pts[:, 1])
        corners = {(float(x), float(y)) for x in xs for y in ys}
        if len(pts) != 4 or len(xs) != 2 or len(ys) != 2 or {tuple(p) for p in pts} != corners:
            raise KiteFileError(
                f"{where} is not an axis-aligned rectangle (a kite sail is a union of "
                f"rectangles parallel to its axes, paper §3.7): {v!r}"
            )
        x0, y0, x1, y1 = xs[0], ys[0], xs[1], ys[1]
    else:
        x0, y0, x1, y1 = _point(v, where, 4)
    if not (x1 > x0 and y1 > y0):
        raise KiteFileError(f"{where} must have x1 > x0 and y1 > y0 (a positive size), got {v!r}")
    return float(x0), float(y0), float(x1), float(y1)


def _check_keys(d: dict[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise KiteFileError(
            f"unknown key {where + '.' if where else ''}{unknown[0]} "
            f"(allowed: {', '.join(sorted(allowed))})"
        )


def from_dict(doc: dict[str, Any], name: str = "custom") -> KiteParams:
    """Validate a kite description (the TOML schema of ``physics/presets``) into KiteParams."""
    _check_keys(doc, {"name", "description", "notes", "sail", "spar", "bridle", "tail", "aero"}, "")
    sail = doc.get("sail")
    if not isinstance(sail, dict):
        raise KiteFileError("[sail] table is missing")
    _check_keys(sail, {"rectangles", "areal_density", "outline"}, "sail")
    rects_in = sail.get("rectangles")
    if not isinstance(rects_in, list) or not rects_in:
        raise KiteFileError("sail.rectangles must be a non-empty list of rectangles")
    rects = np.array([_rectangle(r, f"sail.rectangles[{i}]") for i, r in enumerate(rects_in)])
    rho_s = _num(sail, "areal_density", "sail")
    strips = decompose(rects, 0)
    if len(strips) == 0:
        raise KiteFileError("sail.rectangles cover no area")
    sail_m, sail_c, sail_i = plate_inertia(rects, rho_s)

    spars_in = doc.get("spar", [])
    if not isinstance(spars_in, list):
        raise KiteFileError("[[spar]] must be an array of tables")
    spars: list[Spar] = []
    for i, s in enumerate(spars_in):
        w = f"spar[{i}]"
        if not isinstance(s, dict):
            raise KiteFileError(f"{w} must be a table")
        _check_keys(s, {"p0", "p1", "width", "thickness", "density", "youngs_modulus", "bows"}, w)
        p0 = _point(s.get("p0"), f"{w}.p0", 2)
        p1 = _point(s.get("p1"), f"{w}.p1", 2)
        if math.dist(p0, p1) <= 0:
            raise KiteFileError(f"{w} has zero length")
        spars.append(
            Spar(
                (p0[0], p0[1]),
                (p1[0], p1[1]),
                _num(s, "width", w),
                _num(s, "thickness", w),
                _num(s, "density", w),
                _num(s, "youngs_modulus", w),
                bool(s.get("bows", False)),
            )
        )
    bowing = [s for s in spars if s.bows]
    if len(bowing) > 1:
        raise KiteFileError("only one spar may have bows = true (the cross spar of eq. 6)")

    mass, cg, inertia = combine([(sail_m, sail_c, sail_i), *(rod_inertia(s) for s in spars)])
    if not mass > 0:
        raise KiteFileError(f"kite mass must be > 0 kg, got {mass}")
    shift = np.array([cg[0], cg[1]])

    def body(p: tuple[float, ...]) -> tuple[float, float]:
        return (p[0] - shift[0], p[1] - shift[1])

    rects_b = rects - np.array([shift[0], shift[1], shift[0], shift[1]])

    bridle = doc.get("bridle")
    if not isinstance(bridle, dict):
        raise KiteFileError("[bridle] table is missing")
    _check_keys(bridle, {"point"}, "bridle")
    bp = _point(bridle.get("point"), "bridle.point", 3)
    if bp[2] >= 0:
        raise KiteFileError(
            f"bridle.point z must be < 0 (in front of the sail, docs/conventions.md), got {bp[2]}"
        )
    bridle_b = np.array([bp[0] - shift[0], bp[1] - shift[1], bp[2]])

    tails_in = doc.get("tail", [])
    if not isinstance(tails_in, list):
        raise KiteFileError("[[tail]] must be an array of tables")
    tails: list[Tail] = []
    for i, t in enumerate(tails_in):
        w = f"tail[{i}]"
        if not isinstance(t, dict):
            raise KiteFileError(f"{w} must be a table")
        _check_keys(t, {"attach", "length", "width", "mass_per_length", "segments", "cd"}, w)
        seg = t.get("segments", 10)
        if not isinstance(seg, int) or isinstance(seg, bool) or not 2 <= seg <= 200:
            raise KiteFileError(f"{w}.segments must be an integer 2..200, got {seg!r}")
        tails.append(
            Tail(
                body(_point(t.get("attach"), f"{w}.attach", 2)),
                _num(t, "length", w),
                _num(t, "width", w),
                _num(t, "mass_per_length", w),
                seg,
                _num(t, "cd", w),
            )
        )

    aero = doc.get("aero", {})
    if not isinstance(aero, dict):
        raise KiteFileError("[aero] must be a table")
    _check_keys(aero, {"yaw_damping"}, "aero")
    yaw_damping = (
        _num(aero, "yaw_damping", "aero", positive=False) if "yaw_damping" in aero else 0.0
    )
    if yaw_damping < 0:
        raise KiteFileError(f"aero.yaw_damping must be >= 0, got {yaw_damping}")

    outline_in = sail.get("outline")
    if outline_in is None:
        outline = _union_outline(rects_b)
    else:
        if not isinstance(outline_in, list) or len(outline_in) < 3:
            raise KiteFileError("sail.outline must be a list of at least 3 [x, y] points")
        outline = np.array(
            [body(_point(p, f"sail.outline[{i}]", 2)) for i, p in enumerate(outline_in)]
        )

    span = float(rects[:, 2].max() - rects[:, 0].min())
    height = float(rects[:, 3].max() - rects[:, 1].min())
    bow = bowing[0] if bowing else None
    return KiteParams(
        name=str(doc.get("name", name)),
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
        spars=tuple(
            Spar(body(s.p0), body(s.p1), s.width, s.thickness, s.density, s.youngs_modulus, s.bows)
            for s in spars
        ),
        yaw_damping=yaw_damping,
        cg_offset=shift,
        bow_span=bow.length if bow else span,
        bow_ei=(bow.youngs_modulus * bow.second_moment) if bow else math.inf,
        notes=str(doc.get("notes", "")),
    )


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
    """Load a preset by name (``rectangular``, ``diamond``, ``yakko``) or a TOML file path."""
    p = Path(name_or_path)
    if p.suffix != ".toml":
        p = PRESETS / f"{name_or_path}.toml"
        if not p.exists():
            raise KiteFileError(
                f"unknown kite {name_or_path!r}; presets: {', '.join(preset_names())} "
                "(or give a .toml file)"
            )
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise KiteFileError(f"cannot read kite file {p}: {e.strerror}") from e
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise KiteFileError(f"kite file {p} is not valid TOML: {e}") from e
    return from_dict(doc, p.stem)


def preset_names() -> list[str]:
    """Names of the shipped presets."""
    return sorted(f.stem for f in PRESETS.glob("*.toml"))
