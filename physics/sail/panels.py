"""The bowed sail's surface, and the lift and drag of its strips as tilted panels (numba).

The sail takes the shape of its bowing cross spars. A cloth point (s, y) (the flat sail's body
coordinates, m) of a kite whose spar b at height y_b is bowed to depth d_b with chord ratio λ_b
sits at

    X = x_c + (s − x_c) λ,   Z = d (3u² − u³)/2,   u = min(|s − x_c| / (l/2), 1),

the tips swept back (+z, downwind) by d relative to the centre, where the bridle pulls — eq. (6)'s
curve about its centre, scaled to the spar's depth and chord (docs/physics.md). Between two bowing
spars d and λ are interpolated linearly in y; beyond the outermost they are held.

Each strip of the paper's two decompositions is cut at the spars' centre x_c into panels, each a
flat plate from its cloth edges' points: its chord (X, Z) slope tilts it about the body y axis by
θ, its normal n = (−sin θ, 0, cos θ). A panel sees the flow at its working point turned into its
own frame, and takes the coefficients of its whole strip (aspect ratio, chord, r(α)) on its own
cloth area (the geometry now does what S = S₀·l′/l did). So in a sideslip the two halves meet the
wind at different angles (dihedral) and the tilted panels have side area (the keel). The paper's
split of the work is kept where it can be: a pitch panel gives its whole force (its normal force
now has a side part) and its whole moment — the paper's flat pitch strip drops its moment about
the centreline, but on a bowed sail that is where the dihedral effect lives: in a sideslip the
windward half's normal force grows and the leeward half's shrinks (it also damps a rotation about
the centreline, whose normal flow grows across the span); a roll panel gives its chordwise (side)
force with the roll moment of its whole force and its yaw moment. With no bow (θ = 0, Z = 0) the
forces and the pitch and yaw moments are the paper's strip's, up to rounding; the moment about
the centreline adds the pitch strips' damping of a rotation about it (docs/physics.md).
"""

from __future__ import annotations

import math

import numba as nb

from physics import aero


@nb.njit(cache=True, error_model="numpy", inline="always")
def surface(sp, k, depth, chord, s, y):
    """(X, Z) m, body frame: where kite ``k``'s cloth point (s, y) m sits on its bowed sail.
    ``sp``: :class:`physics.sail.spars.Spars`; depth, chord (B,): the spars' bend now."""
    b0, b1 = sp.start[k], sp.stop[k]
    j0 = b0
    j1 = b0
    f = 0.0
    if b1 - b0 > 1:
        if y <= sp.y[b0]:
            j0 = j1 = b0
        elif y >= sp.y[b1 - 1]:
            j0 = j1 = b1 - 1
        else:
            j0 = b0
            while sp.y[j0 + 1] < y:
                j0 += 1
            j1 = j0 + 1
            f = (y - sp.y[j0]) / (sp.y[j1] - sp.y[j0])
    x_out = 0.0
    z_out = 0.0
    for j, wt in ((j0, 1.0 - f), (j1, f)):
        if wt == 0.0:
            continue
        xc = sp.xc[j]
        u = min(abs(s - xc) / (0.5 * sp.length[j]), 1.0)
        x_out += wt * (xc + (s - xc) * chord[j])
        z_out += wt * depth[j] * u * u * (1.5 - 0.5 * u)
    return x_out, z_out


@nb.njit(cache=True, error_model="numpy", inline="always")
def strip_loads(sp, k, depth, chord, u, w, plane, rect, rho, model, table, r_table, f, p, ul, acc):
    """Add strip ``rect`` (4,) m (x0, y0, x1, y1, cloth) of kite ``k`` as bowed panels to
    ``acc`` (6,): body force (N) and moment about the CG (N m).

    u: (3,) m/s, the air's velocity relative to the CG, body frame (wind − kite velocity).
    w: (3,) rad/s, body angular velocity (the flow at a panel is u − ω × r). plane:
    aero.PLANE_PITCH or PLANE_ROLL. f, p, ul: (3,) scratch (given: an allocation here, once a
    strip, cost more than the strip's arithmetic).
    """
    x0, y0, x1, y1 = rect[0], rect[1], rect[2], rect[3]
    ym = 0.5 * (y0 + y1)
    xs = 0.5 * (x0 + x1)
    split = sp.xc[sp.start[k]]
    n_panels = 2 if x0 < split < x1 else 1
    for i in range(n_panels):
        xa = x0 if i == 0 else split
        xb = x1 if (n_panels == 1 or i == 1) else split
        weight = (xb - xa) / (x1 - x0)
        xa_b, za = surface(sp, k, depth, chord, xa, ym)
        xb_b, zb = surface(sp, k, depth, chord, xb, ym)
        dx = xb_b - xa_b
        dz = zb - za
        ln = math.sqrt(dx * dx + dz * dz)
        c = dx / ln
        sn = dz / ln
        xm = 0.5 * (xa_b + xb_b)
        zm = 0.5 * (za + zb)
        rx, ry, rz = xm, ym, zm
        for _ in range(2):
            # The flow at the working point, turned into the panel's frame (x' along its chord
            # across the span, z' its normal).
            v0 = u[0] - (w[1] * rz - w[2] * ry)
            v1 = u[1] - (w[2] * rx - w[0] * rz)
            v2 = u[2] - (w[0] * ry - w[1] * rx)
            ul[0] = c * v0 + sn * v2
            ul[1] = v1
            ul[2] = -sn * v0 + c * v2
            aero.strip_force(ul, plane, x0, y0, x1, y1, weight, rho, model, table, r_table, f, p)
            if plane == aero.PLANE_PITCH:
                rx, ry, rz = xm, p[1], zm
            else:
                along = p[0] - xs  # the working point's offset along the strip (cloth)
                rx, ry, rz = xm + c * along, ym, zm + sn * along
        if plane == aero.PLANE_PITCH:
            fx = -sn * f[2]
            fy = f[1]
            fz = c * f[2]
            acc[0] += fx
            acc[1] += fy
            acc[2] += fz
            acc[3] += ry * fz - rz * fy
            acc[4] += rz * fx - rx * fz  # the halves' unequal push in a sideslip: dihedral
            acc[5] += rx * fy - ry * fx
        else:
            side = c * f[0]
            acc[0] += side
            acc[4] += rz * (c * f[0] - sn * f[2]) - rx * (sn * f[0] + c * f[2])
            acc[5] += -ry * side
