"""Our core against MuJoCo in the same run, on the same tethered plate (issue 22; docs/bench.md).

The plate is the rectangular kaku-dako without its tails (a rigid 0.5 × 0.7 m plate, 46.8 g) on a
30 m line cut into 20 or 100 segments, held at a fixed hand in a uniform 5 m/s wind, dt = 1 ms.
Every number of the MuJoCo model is read from our core's own launch state (:func:`plate`): the
hand, each node's position, mass and drag area, each segment's rest length, the kite's mass,
inertia tensor, planform, bridle point, position and attitude, gravity, air density and the wind.
The MJCF is written here, in code (:func:`rope_mjcf`, :func:`chain_mjcf`).

**The string in MuJoCo: point masses and rope tendons** (the figures ``core_vs_mujoco_*``). Each
free node of our line (1 … N−1; node 0 is held by the hand, node N is the bridle) is a body with
three slide joints — a point mass with our node's mass and 3 degrees of freedom, as ours — and
each segment is a spatial tendon between sites on neighbouring nodes (the hand's site, the kite's
bridle site at the ends) whose length is limited to our rest length: a unilateral, soft
constraint. That is our string's physics: point masses, one axial link per segment that holds the
length and never pushes, no bending stiffness, no rotational inertia of the line; the masses'
mass matrix is diagonal as ours is. What differs is the law of the stretch: ours is springs
(EA = 1500 N, kd = 450 N s, implicit) and a projection that caps the strain; MuJoCo's is its soft
constraint (time constant 2 dt, the stiffest it recommends, :data:`ROPE_SOLREF`; impedance 0.99,
:data:`ROPE_SOLIMP`), set so its strain in flight is of the same order as ours.

**The other idiom, a joint chain** (the figures ``*_joint_chain_*``): N bodies nested each in the
last, each with a ball joint at its node and its point mass at the next, the kite on a ball joint
at the bridle — what MuJoCo's ``composite type="cable"`` builds, less its bending plugin. The links
are rigid (they push), every link has a spin about its axis that the string has not (it gets the
node's small inertia), and the mass matrix of a serial chain is dense, so its cost grows faster
with N. It is timed too, so the choice of the rope for the headline can be judged; the last link
carries the bridle's half segment of line (ours pins that to the kite), as a link needs a mass.

**Aerodynamics are MuJoCo's own**, not the paper's CL/CD tables: ``<option density wind>`` and
its fluid models. The kite's box has ``fluidshape="ellipsoid"`` (blunt and slender drag, Kutta
lift, Magnus force, added mass, from the ellipsoid in the box; default coefficients), so a
plate at an angle to the wind gets drag and a lift-like force. Each node uses the inertia-box
model (a quadratic drag on the faces of its body's equivalent inertia box, C_D = 1): its isotropic
inertia is chosen so that each face has our node's drag area (line diameter × the half segments
beside it), where ours drags only the cross-flow. No force is added from Python. Both models
hold what touches the ground (a plane: MuJoCo's box and node spheres against it, friction
``ground_mu``); nothing does in the timed flight.

**Timing**, like with like: one compiled block call each — our ``sim.advance`` of ``steps`` steps
(:func:`bench.before_worker.rate`, as ``bench.bench_physics`` times the core) against one
``mujoco.mj_step(model, data, nstep=steps)`` — after the same 2 000 untimed steps from the same
launch state (numba's compile or cache load on our side, the launch settling on both). Each
figure is the best of a few batches, the three models taken in turn in each round so a busy
machine slows all alike. One core: both step loops are single-threaded. Both models use
semi-implicit Euler (MuJoCo's ``integrator="Euler"``) at 1 ms and MuJoCo's default solver
(Newton); no Python runs per step on either side.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from bench.before_worker import WIND_SPEED, rate
from physics import shapes, sim, wind

SEGMENTS = (20, 100)
"""Segment counts of the 30 m line that are compared."""

LINE_LENGTH = 30.0
"""m, the line's rest length (our default): 1.5 m segments at 20, 0.3 m (our default) at 100."""

DT = 1e-3
"""s, the step of both models (our default physics step)."""

WARM_STEPS = 2000
"""Untimed steps before each batch on both sides (as ``before_worker.rate``'s warm-up)."""

PLATE_THICKNESS = 3.5e-3
"""m, the box's thickness: our plate is flat, MuJoCo's box and its fluid ellipsoid need a third
axis; the thickest spar's section (3.5 mm). It changes no mass; the inertia gains m t²/12 about
the plate's two in-plane axes (``_kite_body``)."""

ROPE_SOLREF = (2 * DT, 1.0)
"""MuJoCo ``solreflimit`` (time constant s, damping ratio) of each segment's rope tendon: the
stiffest MuJoCo recommends at this timestep (2 dt), critically damped. A numerical knob: it sets
how far MuJoCo's line stretches, not a property of the line."""

ROPE_SOLIMP = (0.99, 0.99, 0.001)
"""MuJoCo ``solimplimit`` of the rope tendons (d0, dwidth, width m): impedance 0.99 in place of
MuJoCo's 0.9–0.95, so the line's strain in flight is of our line's order (measured: 0.03 % at 20
segments, 0.7 % at 100, against our 0.3–0.6 %; MuJoCo's default let the 100-segment line stretch
3–6 %). Numerical, like ``ROPE_SOLREF``; it did not change MuJoCo's cost (one solver iteration a
step either way)."""

STRINGS = ("rope", "chain")
"""The two MuJoCo strings (module docstring): the rope is the headline's peer."""

SKIPPED = {"mujoco_peer_skipped": "install the bench extra: pip install -e '.[bench]'"}
"""What :func:`run` returns when mujoco is not importable."""


@dataclass(frozen=True)
class Plate:
    """The tethered plate, as our core launches it: what both models are built from.

    segments: N. dt: s. gravity: m/s² (down −Z). rho: kg/m³. wind: (3,) m/s, world frame.
    ground_mu: Coulomb coefficient on the ground. line_diameter: m.
    nodes: (N + 1, 3) m, world frame, the line's nodes at launch, the hand's first, the bridle last.
    rest: (N,) m, each segment's rest length. node_mass: (N + 1,) kg, node_area: (N + 1,) m², each
        node's share (half of each segment beside it) of the line's mass and drag area.
    kite_mass: kg. inertia: (3, 3) kg m² about the CG, body frame. plate_centre: (3,) m and
        plate_half: (3,) m, the planform's bounding box (centre, half-extents) in the body frame.
    bridle: (3,) m, body frame. kite_pos: (3,) m, the CG, world frame. kite_quat: (4,) (w, x, y, z).
    """

    segments: int
    dt: float
    gravity: float
    rho: float
    wind: np.ndarray
    ground_mu: float
    line_diameter: float
    nodes: np.ndarray
    rest: np.ndarray
    node_mass: np.ndarray
    node_area: np.ndarray
    kite_mass: float
    inertia: np.ndarray
    plate_centre: np.ndarray
    plate_half: np.ndarray
    bridle: np.ndarray
    kite_pos: np.ndarray
    kite_quat: np.ndarray


def core_params(segments: int) -> sim.SimParams:
    """Our sky of the plate: the tailless rectangular kite on a 30 m line of ``segments``."""
    kite = dataclasses.replace(shapes.load("rectangular"), tails=())
    line = sim.LineParams(length=LINE_LENGTH, segment_length=LINE_LENGTH / segments)
    return sim.SimParams(kites=(kite,), line=line)


def core_wind() -> wind.AnalyticWind:
    """The uniform wind both models fly in (toward +X, ``WIND_SPEED`` m/s)."""
    return wind.AnalyticWind(WIND_SPEED)


def plate(params: sim.SimParams) -> Plate:
    """The numbers of our core's launch state of ``params`` (one kite, no tails)."""
    st = sim.initial_state(params)
    c = int(params.packed.model.k_string[0])
    start, count = int(params.packed.model.c_start[c]), int(st.chain_count[c])
    rows = slice(start, start + count)
    kite = params.kites[0]
    x0, y0 = kite.rectangles[:, :2].min(axis=0)
    x1, y1 = kite.rectangles[:, 2:].max(axis=0)
    w = core_wind()
    return Plate(
        segments=count - 1,
        dt=DT,
        gravity=params.gravity,
        rho=params.rho,
        wind=w.speed * wind.direction_vector(w.direction_deg),
        ground_mu=params.ground_mu,
        line_diameter=params.line.diameter,
        nodes=st.node_pos[rows].copy(),
        rest=st.seg_rest[start : start + count - 1].copy(),
        node_mass=st.node_mass[rows].copy(),
        node_area=st.node_area[rows].copy(),
        kite_mass=kite.mass,
        inertia=np.array(kite.inertia),
        plate_centre=np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0]),
        plate_half=np.array([(x1 - x0) / 2, (y1 - y0) / 2, PLATE_THICKNESS / 2]),
        bridle=np.array(kite.bridle),
        kite_pos=st.kite_pos[0].copy(),
        kite_quat=st.kite_quat[0].copy(),
    )


def _v(a: Any) -> str:
    return " ".join(f"{float(x):.12g}" for x in np.ravel(a))


def _header(p: Plate, name: str) -> str:
    return (
        f'<mujoco model="{name}">\n'
        '<compiler angle="radian" autolimits="true"/>\n'
        f'<option timestep="{p.dt:.12g}" integrator="Euler" gravity="0 0 {-p.gravity:.12g}" '
        f'density="{p.rho:.12g}" viscosity="0" wind="{_v(p.wind)}"/>\n'
        '<default><geom contype="1" conaffinity="0" '
        f'friction="{p.ground_mu:.12g} 0.005 0.0001"/></default>\n'
    )


def _floor() -> str:
    return '<geom name="ground" type="plane" size="0 0 1" contype="0" conaffinity="1"/>\n'


def _node_inertial(mass: float, area: float, pos: Any = (0.0, 0.0, 0.0)) -> str:
    """A point mass whose inertia-box (MuJoCo's fluid model) has faces of ``area`` m²: half-side
    r = √(3 I / 2m) = √area / 2, so I = m · area / 6."""
    i = mass * area / 6.0
    return f'<inertial pos="{_v(pos)}" mass="{mass:.12g}" diaginertia="{_v([i, i, i])}"/>'


def _kite_body(p: Plate, pos: Any, joint: str) -> str:
    # A flat plate's Izz = Ixx + Iyy exactly, which MuJoCo refuses within rounding (A + B >= C):
    # the box's thickness adds m t²/12 about the two in-plane axes (2.5e-5 of the smaller).
    i = p.inertia + p.kite_mass * (2 * p.plate_half[2]) ** 2 / 12 * np.diag([1.0, 1.0, 0.0])
    full = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
    return (
        f'<body name="kite" pos="{_v(pos)}" quat="{_v(p.kite_quat)}">\n  {joint}\n'
        f'  <inertial pos="0 0 0" mass="{p.kite_mass:.12g}" fullinertia="{_v(full)}"/>\n'
        f'  <geom name="plate" type="box" pos="{_v(p.plate_centre)}" size="{_v(p.plate_half)}" '
        'fluidshape="ellipsoid"/>\n'
        f'  <site name="bridle" pos="{_v(p.bridle)}"/>\n</body>\n'
    )


def rope_mjcf(p: Plate) -> str:
    """MJCF of the plate on a rope: point-mass nodes on slide joints, one length-limited tendon
    a segment (module docstring)."""
    r = p.line_diameter / 2
    out = [_header(p, f"tethered plate, rope of {p.segments}"), "<worldbody>\n", _floor()]
    out.append(f'<site name="n0" pos="{_v(p.nodes[0])}"/>\n')
    for i in range(1, p.segments):
        out.append(
            f'<body name="n{i}" pos="{_v(p.nodes[i])}">'
            '<joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>'
            '<joint type="slide" axis="0 0 1"/>'
            f"{_node_inertial(p.node_mass[i], p.node_area[i])}"
            f'<geom type="sphere" size="{r:.12g}"/><site name="n{i}"/></body>\n'
        )
    out.append(_kite_body(p, p.kite_pos, "<freejoint/>"))
    out.append("</worldbody>\n<tendon>\n")
    sites = [f"n{i}" for i in range(p.segments)] + ["bridle"]
    for i in range(p.segments):
        out.append(
            f'<spatial name="seg{i}" range="0 {p.rest[i]:.12g}" '
            f'solreflimit="{_v(ROPE_SOLREF)}" solimplimit="{_v(ROPE_SOLIMP)}">'
            f'<site site="{sites[i]}"/>'
            f'<site site="{sites[i + 1]}"/></spatial>\n'
        )
    out.append("</tendon>\n</mujoco>\n")
    return "".join(out)


def chain_mjcf(p: Plate) -> str:
    """MJCF of the plate on a joint chain: link i has a ball joint at node i and its point mass at
    node i + 1; the kite hangs on a ball joint at the bridle (module docstring)."""
    r = p.line_diameter / 2
    n = p.segments
    nodes = p.nodes
    # Every frame keeps the world's axes at launch: a child's pos is its node less its parent's.
    inner = _kite_body(p, p.kite_pos - nodes[n - 1], f'<joint type="ball" pos="{_v(p.bridle)}"/>')
    for i in range(n - 1, -1, -1):
        tip = nodes[i + 1] - nodes[i]
        pos = nodes[i] - (nodes[i - 1] if i > 0 else 0.0)
        inner = (
            f'<body name="link{i}" pos="{_v(pos)}"><joint type="ball"/>'
            f"{_node_inertial(p.node_mass[i + 1], p.node_area[i + 1], tip)}"
            f'<geom type="sphere" pos="{_v(tip)}" size="{r:.12g}"/>\n{inner}</body>\n'
        )
    head = _header(p, f"tethered plate, joint chain of {n}")
    return f"{head}<worldbody>\n{_floor()}{inner}</worldbody>\n</mujoco>\n"


def build(p: Plate, string: str = "rope") -> tuple[Any, Any]:
    """The MuJoCo model and data of ``p`` with ``string`` ("rope" or "chain"); raises
    ImportError without mujoco."""
    import mujoco

    if string not in STRINGS:
        raise ValueError(f"string must be one of {STRINGS}, got {string!r}")
    xml = rope_mjcf(p) if string == "rope" else chain_mjcf(p)
    m = mujoco.MjModel.from_xml_string(xml)
    return m, mujoco.MjData(m)


def mujoco_rate(p: Plate, string: str, steps: int) -> float:
    """Steps per second of one ``mj_step(m, d, nstep=steps)`` from a fresh launch, after
    WARM_STEPS untimed steps."""
    import mujoco

    m, d = build(p, string)
    mujoco.mj_step(m, d, nstep=WARM_STEPS)
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=steps)
    return steps / (time.perf_counter() - t0)


def run(quick: bool = False) -> dict:
    try:
        import mujoco  # noqa: F401  (the bench extra)
    except ImportError:
        return dict(SKIPPED)
    steps = {20: 1000, 100: 500} if quick else {20: 4000, 100: 2000}
    reps = 2 if quick else 3
    w = core_wind()
    jobs: dict[tuple[str, int], Callable[[], float]] = {}
    for n in SEGMENTS:
        params = core_params(n)
        p = plate(params)
        k = steps[n]
        jobs["core", n] = lambda params=params, k=k: rate(sim, params, w, 1, k)
        for s in STRINGS:
            jobs[s, n] = lambda p=p, s=s, k=k: mujoco_rate(p, s, k)
    best = {key: 0.0 for key in jobs}
    for _ in range(reps):
        for key, job in jobs.items():
            best[key] = max(best[key], job())
    out: dict = {}
    for n in SEGMENTS:
        core, rope, chain = best["core", n], best["rope", n], best["chain", n]
        out[f"core_steps_per_s_{n}_segments"] = round(core)
        out[f"mujoco_steps_per_s_{n}_segments"] = round(rope)
        out[f"core_vs_mujoco_{n}_segments"] = round(core / rope, 2)
        out[f"mujoco_joint_chain_steps_per_s_{n}_segments"] = round(chain)
        out[f"core_vs_mujoco_joint_chain_{n}_segments"] = round(core / chain, 2)
    return out


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
