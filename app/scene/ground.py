"""The ground and the sky: a flat field to the horizon around the terrain mesh, joined to it by a
skirt, and the sky's background gradient.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

HORIZON_M = 5000.0
"""m: half-size of the flat field around the terrain (fogged long before its edge)."""
SKIRT_Z = -1.0
"""m: the terrain's edge skirt reaches down to this height, below the field at z = 0."""
CAMERA_FAR_M = 2.0 * HORIZON_M
"""m: far clipping distance asked of the browsers' cameras (viser's 1000 m would show sky under
the field seen from a high kite)."""


Mesh = tuple[np.ndarray, np.ndarray]


def _field(
    inner: tuple[float, float, float, float], horizon: float, hole: bool
) -> tuple[np.ndarray, np.ndarray]:
    """A level field at z = 0 over the square ±horizon m as a grid whose cells grow ×1.5 away
    from the rectangle ``inner`` (x0, x1, y0, y1) m, which is left out when ``hole``. Modest
    cells, not two huge triangles: the browser shades huge slivers seen at a grazing angle in
    wedges (measured with Chromium's software renderer). V (N, 3), F (M, 3)."""

    def axis(a0: float, a1: float) -> np.ndarray:
        step = (a1 - a0) / 8
        lo, hi, d = [], [], step
        x = a1
        while x < horizon:
            d *= 1.5
            x = min(x + d, horizon)
            hi.append(x)
        x, d = a0, step
        while x > -horizon:
            d *= 1.5
            x = max(x - d, -horizon)
            lo.append(x)
        return np.concatenate([lo[::-1], np.linspace(a0, a1, 9), hi])

    x0, x1, y0, y1 = inner
    xs, ys = axis(x0, x1), axis(y0, y1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    v = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    ny = len(ys)
    i, j = np.meshgrid(np.arange(len(xs) - 1), np.arange(ny - 1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    if hole:
        mid_x, mid_y = 0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1])
        keep = ~((x0 < mid_x) & (mid_x < x1) & (y0 < mid_y) & (mid_y < y1))
        i, j = i[keep], j[keep]
    a = i * ny + j
    b, c, d = a + ny, a + ny + 1, a + 1
    return v, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def ground_mesh(
    heightfield: Any = None, heading_deg: float = 0.0, horizon: float = HORIZON_M
) -> tuple[Mesh | None, Mesh]:
    """The ground, world frame, as (terrain, field) meshes of V (N, 3) float32 m and F (M, 3)
    uint32: the terrain (``physics.terrain.mesh``; None when ``heightfield`` is None), and a level
    field at z = 0 out to ``horizon`` m from the origin, with the terrain's footprint cut out
    and a skirt from the terrain's edge down to :data:`SKIRT_Z` (so from the side there is
    never sky under the ground). The map's +x points ``heading_deg`` from world +X toward +Y.
    Two meshes: the field and skirt are drawn flat-shaded, the terrain smooth."""
    if heightfield is None:
        v, f = _field((-100.0, 100.0, -100.0, 100.0), horizon, hole=False)
        return None, (v.astype(np.float32), f.astype(np.uint32))
    from physics import terrain

    v, f = terrain.mesh(heightfield)
    nx, ny = heightfield.shape
    # The edge of the map as a loop of vertex indices (vertex i·ny + j is sample [i, j]).
    loop = np.concatenate(
        [
            np.arange(nx) * ny,  # j = 0
            (nx - 1) * ny + np.arange(1, ny),  # i = nx − 1
            np.arange(nx - 2, -1, -1) * ny + (ny - 1),  # j = ny − 1
            np.arange(ny - 2, 0, -1),  # i = 0
        ]
    )
    n = len(loop)
    x0, x1, y0, y1 = heightfield.extent
    h = max(horizon, 2.0 * max(abs(x0), abs(x1), abs(y0), abs(y1)))
    field_v, field_f = _field((x0, x1, y0, y1), h, hole=True)
    # The skirt: from the map's edge down past the field, vertex for vertex along the edge.
    top = v[loop]
    foot = top.copy()
    foot[:, 2] = SKIRT_Z
    k = np.arange(n)
    k2 = (k + 1) % n
    m = len(field_v)
    skirt_f = np.concatenate(
        [np.stack([m + k, m + n + k, m + n + k2], 1), np.stack([m + k, m + n + k2, m + k2], 1)]
    )
    fv = np.concatenate([field_v, top, foot])
    ff = np.concatenate([field_f, skirt_f])
    c, s = math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))

    def turned(p: np.ndarray) -> np.ndarray:
        return np.column_stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1], p[:, 2]])

    return (
        (turned(v).astype(np.float32), f.astype(np.uint32)),
        (turned(fv).astype(np.float32), ff.astype(np.uint32)),
    )


def sky_image(height: int = 256) -> np.ndarray:
    t = np.linspace(0, 1, height)[:, None, None]
    top, bottom = np.array([95, 150, 215.0]), np.array([222, 236, 246.0])
    img = (top * (1 - t) + bottom * t).repeat(4, axis=1)
    return img.astype(np.uint8)
