"""The core of the wind package: the :class:`Wind` protocol, the :class:`WindField` arrays and
the compiled samplers. It imports no wind model (``analytic``, ``fluid`` and ``gusts`` import it).

A wind model answers two questions: what is the wind velocity (m/s, world frame) at N points at
time t, and how does it move on by dt. The simulation's hot loop runs in numba, so each model also
hands out a :class:`WindField`: a small set of arrays that :func:`sample_into` evaluates inside
compiled code without calling back into Python. The field stays valid until the next ``advance``.

Profiles understood by :func:`sample_into` (``WindField.profile``):

- ``PROFILE_UNIFORM`` (0): the same velocity everywhere.
- ``PROFILE_LOG`` (1): log-law boundary layer, ``U(z) = U_ref · ln(z/z0) / ln(z_ref/z0)`` above
  the ground (z measured from ``ground_z``), zero at and below ``z0``.
- ``PROFILE_GRID`` (2): trilinear sampling of node-centred velocities on a regular grid, blended
  linearly in time between two snapshots (``grid0`` at ``t0`` and ``grid1`` at ``t1``) so that a
  fluid stepped at its own rate still gives a smooth wind between its steps. The grid lies in its
  own frame, whose +x axis is the wind direction (``base`` direction), turned about the world z
  axis through the origin.

On top of any profile, a frozen-turbulence gust series (Taylor's hypothesis) may be added: a
fluctuation series ``gust`` (M, 3) m/s laid out along the mean wind direction with spacing ``ds``
(m) and convected at ``convect`` m/s, so the gust a point sees depends on ``x·d − convect·t``.
A spatially uniform, time-limited gust (``pulse``) serves tests and the player's "gust" button.

See docs/conventions.md for the frame: +Z up, ``direction_deg`` 0 blows toward +X.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple, Protocol, runtime_checkable

import numba as nb
import numpy as np

if TYPE_CHECKING:
    from physics.terrain import Heightfield

PROFILE_UNIFORM = 0
PROFILE_LOG = 1
PROFILE_GRID = 2

# Indices into WindField.base.
B_SPEED, B_DX, B_DY, B_DZ, B_ZREF, B_Z0, B_GROUND = 0, 1, 2, 3, 4, 5, 6
# Indices into WindField.grid_meta.
G_OX, G_OY, G_OZ, G_HX, G_HY, G_HZ, G_T0, G_T1 = 0, 1, 2, 3, 4, 5, 6, 7
# Indices into WindField.gust_meta.
U_DS, U_CONVECT, U_ON = 0, 1, 2
# Indices into WindField.pulse: a uniform extra velocity (vx, vy, vz) m/s, active while
# t_start <= t < t_end.
P_VX, P_VY, P_VZ, P_T0, P_T1 = 0, 1, 2, 3, 4


class WindField(NamedTuple):
    """Arrays that describe the wind to compiled code (see :func:`sample_into`).

    profile: int, one of ``PROFILE_*``.
    base: (8,) float64: speed m/s, unit direction (3,), reference height m, roughness z0 m,
        ground height m, unused.
    grid0, grid1: (nx, ny, nz, 3) float64 m/s, node-centred velocities at times t0 and t1
        (shape (1, 1, 1, 3) when the profile is not a grid).
    grid_meta: (8,) float64: grid origin (3,) m (position of node [0, 0, 0]), node spacing (3,) m,
        t0 s, t1 s.
    gust: (M, 3) float64 m/s, frozen-turbulence fluctuations (M >= 2; zeros when off).
    gust_meta: (4,) float64: spacing ds m, convection speed m/s, on (1.0) / off (0.0), unused.
    pulse: (5,) float64: uniform extra velocity (3,) m/s, start time s, end time s.
    """

    profile: int
    base: np.ndarray
    grid0: np.ndarray
    grid1: np.ndarray
    grid_meta: np.ndarray
    gust: np.ndarray
    gust_meta: np.ndarray
    pulse: np.ndarray


@runtime_checkable
class Wind(Protocol):
    """What every wind model offers the simulation and the app.

    Implemented explicitly by :class:`physics.wind.analytic.AnalyticWind`,
    :class:`physics.wind.fluid.FluidWind` and :class:`physics.wind.gusts.GustyWind`; callers use
    these members only, never probe a model's attributes.
    """

    def sample(self, points: np.ndarray, t: float) -> np.ndarray:
        """Wind velocity at ``points`` (N, 3) m, world frame, time ``t`` s → (N, 3) m/s."""
        ...

    @property
    def evolves(self) -> bool:
        """Whether :meth:`advance` changes the field (a running fluid) or does nothing (an
        analytic, frozen or gusty-over-those wind, whose field holds for any span of time: a
        flight may take it once for many rows, physics.sim.advance_rows)."""
        ...

    def advance(self, t: float, dt: float) -> None:
        """Move the wind from time ``t`` to ``t + dt`` (s). Analytic winds do nothing."""
        ...

    def notices(self) -> list[str]:
        """Human-readable notices about the model's own numerics since the last call, each kind
        once in the model's life (a fluid's CFL substeps or runaway reset); [] for most calls and
        always for analytic winds. For the caller to show once, instead of warnings."""
        ...

    def field(self) -> WindField:
        """The arrays :func:`sample_into` needs; valid until the next ``advance``/``retune``."""
        ...

    def terrain(self) -> Heightfield | None:
        """The ground the wind flows over (a fluid's heightfield), None for open flat ground.

        The simulation's ground contact should use the same ground: ``SimParams(terrain=...)``.
        """
        ...

    @property
    def heading_deg(self) -> float:
        """Deg from +X toward +Y of the world direction of the terrain's (and grid's) own +x axis.

        A fluid lays its grid and terrain out along its wind, so this is its wind direction; a
        wind with no terrain of its own (analytic) says 0.0 (``SimParams.terrain_heading_deg``).
        """
        ...

    @property
    def mean_speed(self) -> float:
        """The mean wind speed, m/s (at the reference height for a log-law or fluid inflow)."""
        ...

    @property
    def direction_deg(self) -> float:
        """The mean wind direction, deg from +X toward +Y (the direction it blows toward)."""
        ...

    def retune(self, speed: float, direction_deg: float) -> bool:
        """Set the mean ``speed`` (m/s) and ``direction_deg`` (deg) in place if the model allows
        it; True if it did. False (and nothing changed) when the model must be rebuilt instead
        (a fluid: its grid is laid out along the wind and spun up at its speed)."""
        ...


def direction_vector(direction_deg: float) -> np.ndarray:
    """Unit horizontal vector (3,) the wind blows toward, ``direction_deg`` from +X toward +Y."""
    a = math.radians(direction_deg)
    return np.array([math.cos(a), math.sin(a), 0.0])


_NO_GRID = np.zeros((1, 1, 1, 3))
_NO_GRID_META = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0])
_NO_GUST = np.zeros((2, 3))
_NO_GUST_META = np.array([1.0, 0.0, 0.0, 0.0])
NO_PULSE = np.array([0.0, 0.0, 0.0, 0.0, 0.0])  # WindField.pulse of no pulse (copy it)


def make_field(
    profile: int,
    speed: float,
    direction_deg: float,
    z_ref: float = 10.0,
    z0: float = 0.03,
    ground_z: float = 0.0,
    grid0: np.ndarray | None = None,
    grid1: np.ndarray | None = None,
    grid_meta: np.ndarray | None = None,
    gust: np.ndarray | None = None,
    gust_meta: np.ndarray | None = None,
    pulse: np.ndarray | None = None,
) -> WindField:
    """Assemble a :class:`WindField`; arguments as its fields (speed m/s, heights m, angle deg)."""
    d = direction_vector(direction_deg)
    base = np.array([speed, d[0], d[1], d[2], z_ref, z0, ground_z, 0.0])
    return WindField(
        profile,
        base,
        _NO_GRID if grid0 is None else grid0,
        (_NO_GRID if grid0 is None else grid0) if grid1 is None else grid1,
        _NO_GRID_META if grid_meta is None else grid_meta,
        _NO_GUST if gust is None else gust,
        _NO_GUST_META if gust_meta is None else gust_meta,
        NO_PULSE.copy() if pulse is None else pulse,
    )


@nb.njit(cache=True, inline="always")
def _log_factor(z: float, z_ref: float, z0: float) -> float:
    if z <= z0:
        return 0.0
    return math.log(z / z0) / math.log(z_ref / z0)


@nb.njit(cache=True, inline="always")
def _trilinear(
    grid: np.ndarray, meta: np.ndarray, px: float, py: float, pz: float, out: np.ndarray
):
    """Add the trilinear sample of ``grid`` at (px, py, pz) to ``out`` (3,); clamps to the box."""
    nx, ny, nz = grid.shape[0], grid.shape[1], grid.shape[2]
    fx = (px - meta[G_OX]) / meta[G_HX]
    fy = (py - meta[G_OY]) / meta[G_HY]
    fz = (pz - meta[G_OZ]) / meta[G_HZ]
    fx = min(max(fx, 0.0), nx - 1.0)
    fy = min(max(fy, 0.0), ny - 1.0)
    fz = min(max(fz, 0.0), nz - 1.0)
    i = min(int(fx), nx - 2) if nx > 1 else 0
    j = min(int(fy), ny - 2) if ny > 1 else 0
    k = min(int(fz), nz - 2) if nz > 1 else 0
    tx = fx - i if nx > 1 else 0.0
    ty = fy - j if ny > 1 else 0.0
    tz = fz - k if nz > 1 else 0.0
    i1 = i + 1 if nx > 1 else i
    j1 = j + 1 if ny > 1 else j
    k1 = k + 1 if nz > 1 else k
    for c in range(3):
        c00 = grid[i, j, k, c] * (1 - tx) + grid[i1, j, k, c] * tx
        c10 = grid[i, j1, k, c] * (1 - tx) + grid[i1, j1, k, c] * tx
        c01 = grid[i, j, k1, c] * (1 - tx) + grid[i1, j, k1, c] * tx
        c11 = grid[i, j1, k1, c] * (1 - tx) + grid[i1, j1, k1, c] * tx
        c0 = c00 * (1 - ty) + c10 * ty
        c1 = c01 * (1 - ty) + c11 * ty
        out[c] += c0 * (1 - tz) + c1 * tz


@nb.njit(cache=True, inline="always")
def sample_point(
    profile: int,
    base: np.ndarray,
    grid0: np.ndarray,
    grid1: np.ndarray,
    grid_meta: np.ndarray,
    gust: np.ndarray,
    gust_meta: np.ndarray,
    pulse: np.ndarray,
    px: float,
    py: float,
    pz: float,
    t: float,
    out: np.ndarray,
):
    """Write the wind velocity (m/s) at point (px, py, pz) m, time t s into ``out`` (3,)."""
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    if profile == PROFILE_GRID:
        # The grid lies in its own frame, +x downwind: turn the point into it (about the world z
        # axis through the origin, the flyer's launch point) and the velocity back out.
        c, s = base[B_DX], base[B_DY]
        gx = c * px + s * py
        gy = -s * px + c * py
        t0 = grid_meta[G_T0]
        t1 = grid_meta[G_T1]
        w1 = 0.0
        if t1 > t0:
            w1 = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
        if w1 < 1.0:
            tmp = np.zeros(3)
            _trilinear(grid0, grid_meta, gx, gy, pz, tmp)
            for k in range(3):
                out[k] += (1.0 - w1) * tmp[k]
        if w1 > 0.0:
            tmp = np.zeros(3)
            _trilinear(grid1, grid_meta, gx, gy, pz, tmp)
            for k in range(3):
                out[k] += w1 * tmp[k]
        ux = c * out[0] - s * out[1]
        out[1] = s * out[0] + c * out[1]
        out[0] = ux
    else:
        s = base[B_SPEED]
        if profile == PROFILE_LOG:
            s *= _log_factor(pz - base[B_GROUND], base[B_ZREF], base[B_Z0])
        out[0] = s * base[B_DX]
        out[1] = s * base[B_DY]
        out[2] = s * base[B_DZ]
    if gust_meta[U_ON] > 0.0:
        m = gust.shape[0]
        along = px * base[B_DX] + py * base[B_DY] + pz * base[B_DZ] - gust_meta[U_CONVECT] * t
        f = along / gust_meta[U_DS]
        f = f - m * math.floor(f / m)  # periodic series
        i = int(f) % m
        i1 = (i + 1) % m
        w = f - math.floor(f)
        for c in range(3):
            out[c] += gust[i, c] * (1.0 - w) + gust[i1, c] * w
    if pulse[P_T0] <= t < pulse[P_T1]:
        out[0] += pulse[P_VX]
        out[1] += pulse[P_VY]
        out[2] += pulse[P_VZ]


@nb.njit(cache=True)
def sample_into(
    profile: int,
    base: np.ndarray,
    grid0: np.ndarray,
    grid1: np.ndarray,
    grid_meta: np.ndarray,
    gust: np.ndarray,
    gust_meta: np.ndarray,
    pulse: np.ndarray,
    points: np.ndarray,
    t: float,
    out: np.ndarray,
):
    """Wind at ``points`` (N, 3) m, time ``t`` s, into ``out`` (N, 3) m/s (fields of WindField)."""
    if (
        profile != PROFILE_GRID
        and not gust_meta[U_ON] > 0.0
        and not (pulse[P_T0] <= t < pulse[P_T1])
    ):
        # A steady analytic wind (the common case, every kite step): the point loop without the
        # per-point branches and calls, the same numbers.
        s = base[B_SPEED]
        dx, dy, dz = base[B_DX], base[B_DY], base[B_DZ]
        log = profile == PROFILE_LOG
        for n in range(points.shape[0]):
            f = _log_factor(points[n, 2] - base[B_GROUND], base[B_ZREF], base[B_Z0]) if log else 1.0
            out[n, 0] = s * f * dx
            out[n, 1] = s * f * dy
            out[n, 2] = s * f * dz
        return
    tmp = np.zeros(3)
    for n in range(points.shape[0]):
        sample_point(
            profile,
            base,
            grid0,
            grid1,
            grid_meta,
            gust,
            gust_meta,
            pulse,
            points[n, 0],
            points[n, 1],
            points[n, 2],
            t,
            tmp,
        )
        out[n, 0] = tmp[0]
        out[n, 1] = tmp[1]
        out[n, 2] = tmp[2]


def sample_field(field: WindField, points: np.ndarray, t: float) -> np.ndarray:
    """Python-side sampling of a :class:`WindField`: ``points`` (N, 3) m → (N, 3) m/s."""
    pts = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    out = np.empty_like(pts)
    sample_field_into(field, pts, float(t), out)
    return out


def log_law(z: np.ndarray, speed_ref: float, z_ref: float, z0: float) -> np.ndarray:
    """Log-law speed (m/s) at heights ``z`` (m above ground): U_ref·ln(z/z0)/ln(z_ref/z0), zero
    at and below z0."""
    z = np.asarray(z, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = speed_ref * np.log(np.maximum(z, z0) / z0) / math.log(z_ref / z0)
    return np.where(z > z0, u, 0.0)


#: m: the highest a kite on the longest line reaches (a 200 m line straight up, with its hand);
#: a log-law wind's speed there bounds what any of its points blows.
TOP_HEIGHT_M = 250.0


def top_speed(field: WindField) -> float:
    """An upper bound (m/s) on the wind speed anywhere in ``field`` at any time: the profile's
    top (its base speed; a log law's at TOP_HEIGHT_M; a grid's fastest node in either snapshot)
    plus the gusts' largest fluctuation and the pulse's speed. For a time-step bound that
    depends on the wind (physics.sim.check_dt)."""
    base = float(abs(field.base[B_SPEED]))
    if field.profile == PROFILE_LOG:
        z_ref, z0 = float(field.base[B_ZREF]), float(field.base[B_Z0])
        base *= max(1.0, math.log(TOP_HEIGHT_M / z0) / math.log(z_ref / z0))
    elif field.profile == PROFILE_GRID:
        base = max(float(np.sqrt((g * g).sum(axis=-1)).max()) for g in (field.grid0, field.grid1))
    gust = 0.0
    if field.gust_meta[U_ON] != 0.0:
        gust = float(np.sqrt((field.gust * field.gust).sum(axis=-1)).max())
    pulse = float(np.linalg.norm(field.pulse[P_VX : P_VZ + 1]))
    return base + gust + pulse


@nb.njit(cache=True)
def sample_field_into(field: WindField, points: np.ndarray, t: float, out: np.ndarray):
    """:func:`sample_into` for a whole :class:`WindField` (one argument for compiled callers)."""
    sample_into(
        field.profile,
        field.base,
        field.grid0,
        field.grid1,
        field.grid_meta,
        field.gust,
        field.gust_meta,
        field.pulse,
        points,
        t,
        out,
    )


@nb.njit(cache=True)
def sample_field_point(field: WindField, px: float, py: float, pz: float, t: float, out):
    """:func:`sample_point` for a whole :class:`WindField`."""
    sample_point(
        field.profile,
        field.base,
        field.grid0,
        field.grid1,
        field.grid_meta,
        field.gust,
        field.gust_meta,
        field.pulse,
        px,
        py,
        pz,
        t,
        out,
    )


class Steady:
    """What every wind that does not evolve shares of the :class:`Wind` protocol: it samples its
    own :meth:`field`, has nothing to step and nothing to report. A subclass gives ``field`` (and
    the protocol's other members); :class:`physics.wind.analytic.AnalyticWind` and
    :class:`physics.wind.frozen.FrozenWind` are such winds."""

    evolves = False

    def field(self) -> WindField:
        raise NotImplementedError

    def sample(self, points: np.ndarray, t: float) -> np.ndarray:
        """Wind (N, 3) m/s at ``points`` (N, 3) m, time ``t`` s."""
        return sample_field(self.field(), points, t)

    def advance(self, t: float, dt: float) -> None:
        """Nothing to do: a steady wind does not evolve."""
        return None

    def notices(self) -> list[str]:
        """None ever: a steady wind has no numerics of its own to report."""
        return []
