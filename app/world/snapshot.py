"""What readers see of the sky: an immutable :class:`Snapshot` taken after each block.

Readers (the scene, the panels, a recording, a source) take :meth:`World.snapshot`, an
immutable copy of the state made after each block of steps (``snapshot.kites`` has one
:class:`KiteView` per kite; the snapshot's own kite fields are kite 0's, the single-kite API).
:func:`take` makes one from the physics' params, state and inputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.world.settings import KiteSettings, Settings
from app.world.slots import Slot
from app.world.sources import source_name
from physics import shapes, sim, wind
from physics.flight import elevation_azimuth


@dataclass(frozen=True)
class KiteView:
    """One kite in a :class:`Snapshot` (copies; units SI, world frame).

    index: position in the sky's kite list now. id: stable slot id (scene node names). settings:
    its KiteSettings. kite: the flown KiteParams. owner: client id of the browser that flies it,
    or None. source: name of the input source steering it. launch (3,) m: the flyer's launch
    point (hand home). pos (3,) m CG; quat (4,) (w, x, y, z) body→world; vel (3,) m/s. hand (3,)
    m. string (n, 3) m its line's nodes, hand first; tails: (m, 3) m node arrays, one per tail.
    tension N; feedback (3,) N = βF·F_spring; hand_force (3,) N the string's pull on the hand;
    aero_force, lift, string_pull (3,) N; alpha rad; airspeed m/s; bow m; area_ratio S/S₀;
    line_length m (current rest length); elevation_deg, azimuth_deg; wind_at_kite (3,) m/s.
    status: physics.sim.KITE_FLYING / KITE_TUMBLED; outcome: physics.sim.SimState.outcome in words;
    spar_broken; spar_stress Pa; crashed: on the ground now; touchdowns: times it came down since
    its launch; landed_at s: when it last did (NaN before any); reach_max (bridle distance / rest
    length, max so far); reach_clamps (steps the reach invariant had to be enforced).
    Fights (docs/fighting.md): cut: its line has parted; cut_at s (NaN while whole); cut_by: the
    kite index whose line wore it through (None: it parted under its own load, or whole);
    contact_force N: the normal force other lines put on its line in the last step; contact_with:
    the kite index whose line pressed hardest (None); wear: the largest fraction (0..1) of a
    segment's strength its line has lost; string_pieces: its string as (n, 3) m polylines, hand
    first (two once cut).
    flight: its flight state, one of physics.states.STATES ("flying", "launching", "crashed",
    "stalled", "overpowered", "tumbled"; thresholds in physics.states); cue: a short "why" for a
    teacher ("" while it flies normally).

    What a kite maker reads (on ``kite``, the flown physics.shapes.KiteParams): ``kite.mass`` kg
    (sail and spars; each tail adds ``length × mass_per_length`` of ``kite.tails``), ``kite.area``
    m² the sail area S₀, ``kite.span`` and ``kite.height`` m, ``kite.bridle`` (3,) m the bridle
    (tow) point in the body frame; here ``alpha`` rad and ``hand`` (3,) m.
    """

    index: int
    id: int
    settings: KiteSettings
    kite: shapes.KiteParams
    owner: int | None
    source: str
    launch: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    vel: np.ndarray
    hand: np.ndarray
    string: np.ndarray
    tails: tuple[np.ndarray, ...]
    tension: float
    feedback: np.ndarray
    hand_force: np.ndarray
    aero_force: np.ndarray
    lift: np.ndarray
    string_pull: np.ndarray
    alpha: float
    airspeed: float
    bow: float
    area_ratio: float
    line_length: float
    elevation_deg: float
    azimuth_deg: float
    wind_at_kite: np.ndarray
    status: int
    outcome: str
    spar_broken: bool
    spar_stress: float
    crashed: bool
    touchdowns: int
    landed_at: float
    reach_max: float
    reach_clamps: int
    flight: str
    cue: str
    cut: bool = False
    cut_at: float = math.nan
    cut_by: int | None = None
    contact_force: float = 0.0
    contact_with: int | None = None
    wear: float = 0.0
    string_pieces: tuple[np.ndarray, ...] = ()


@dataclass(frozen=True)
class Snapshot:
    """An immutable copy of what a renderer or read-out needs, taken after a block of steps.

    t: s simulated time. serial: increases by one per snapshot. kites: one KiteView per kite.
    params: the SimParams. node_pos (M, 3) m all chain nodes; chains: physics.sim.Chain rows of
    node_pos (kind, kite, start, count). physics_rate: simulated s per wall s over the last
    second; steps_per_s. paused; settings: the Settings in force (kite fields: kite 0's); resets:
    count of sky resets so far (divergence, failure or requested).

    What the physics flies in, for drawing it (never the live wind or terrain objects, which the
    physics thread changes): wind_dir_deg: deg from +X toward +Y, the direction the physics' wind
    blows now (``Wind.direction_deg``; not ``settings.wind_dir_deg`` while a fluid for a new
    direction is being built). wind_points (n, 3) m: where the wind arrows stand (a slice along
    the wind through kite 0's flyer, :func:`wind_probe_points`); wind_at_points (n, 3) m/s: the
    wind there at ``t``. The ground the physics flies over is the params' (``ground``,
    ``ground_heading_deg``, ``ground_name``, below).

    Kite 0's fields (the single-kite API, see KiteView): kite, kite_pos, kite_quat, kite_vel,
    hand, tension, feedback, aero_force, lift, string_pull, alpha, airspeed, bow, area_ratio,
    line_length, elevation_deg, azimuth_deg, wind_at_kite, crashed, flight, cue.
    """

    t: float
    serial: int
    kites: tuple[KiteView, ...]
    params: sim.SimParams
    node_pos: np.ndarray
    chains: tuple[sim.Chain, ...]
    physics_rate: float
    steps_per_s: float
    paused: bool
    settings: Settings
    resets: int
    wind_dir_deg: float = 0.0
    wind_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    wind_at_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def ground(self) -> Any:
        """The ground the physics flies over (physics.terrain.Heightfield), None for flat: the
        params' terrain, laid out along :attr:`ground_heading_deg`."""
        return self.params.terrain

    @property
    def ground_heading_deg(self) -> float:
        """Deg from +X toward +Y of the ground's own +x axis in the world."""
        return float(self.params.terrain_heading_deg)

    @property
    def ground_name(self) -> str:
        """The name of the ground the physics flies over ("flat" for none)."""
        hf = self.params.terrain
        return "flat" if hf is None else str(hf.name)

    def _k0(self) -> KiteView:
        return self.kites[0]

    kite = property(lambda self: self._k0().kite)
    kite_pos = property(lambda self: self._k0().pos)
    kite_quat = property(lambda self: self._k0().quat)
    kite_vel = property(lambda self: self._k0().vel)
    hand = property(lambda self: self._k0().hand)
    tension = property(lambda self: self._k0().tension)
    feedback = property(lambda self: self._k0().feedback)
    aero_force = property(lambda self: self._k0().aero_force)
    lift = property(lambda self: self._k0().lift)
    string_pull = property(lambda self: self._k0().string_pull)
    alpha = property(lambda self: self._k0().alpha)
    airspeed = property(lambda self: self._k0().airspeed)
    bow = property(lambda self: self._k0().bow)
    area_ratio = property(lambda self: self._k0().area_ratio)
    line_length = property(lambda self: self._k0().line_length)
    elevation_deg = property(lambda self: self._k0().elevation_deg)
    azimuth_deg = property(lambda self: self._k0().azimuth_deg)
    wind_at_kite = property(lambda self: self._k0().wind_at_kite)
    crashed = property(lambda self: self._k0().crashed)
    flight = property(lambda self: self._k0().flight)
    cue = property(lambda self: self._k0().cue)


WIND_PROBE = (9, 6)
"""Wind arrows along the wind × up (:func:`wind_probe_points`)."""


def wind_probe_points(kite: np.ndarray, launch: np.ndarray, wind_dir_deg: float) -> np.ndarray:
    """Where the wind arrows stand, (n, 3) m world frame: a WIND_PROBE grid on the vertical slice
    along the wind (``wind_dir_deg``) through the flyer's ``launch`` (3,) m, out to beyond the
    ``kite`` (3,) m and up to above it (at least 48 m by 32 m)."""
    reach = max(48.0, 1.15 * float(np.hypot(*(kite[:2] - launch[:2]))))
    top = max(32.0, 1.15 * float(kite[2]))
    if not (math.isfinite(reach) and math.isfinite(top)):  # a kite gone astray: the least slice
        reach, top = 48.0, 32.0
    a = math.radians(wind_dir_deg)
    n_along, n_up = WIND_PROBE
    along, z = np.meshgrid(np.linspace(0, reach, n_along), np.linspace(2, top, n_up), indexing="ij")
    pts = np.stack([along.ravel() * math.cos(a), along.ravel() * math.sin(a), z.ravel()], axis=1)
    pts[:, :2] += launch[:2]
    return pts


def take(
    params: sim.SimParams,
    st: sim.SimState,
    inputs: sim.Inputs,
    wind_model: wind.Wind,
    slots: list[Slot],
    s: Settings,
    flights: list[tuple[str, str]],
    serial: int,
    paused: bool,
    resets: int,
    rate: float,
    steps: float,
) -> Snapshot:
    """The :class:`Snapshot` of the sky now (copies of everything it holds that changes): the
    physics ``params``, state ``st`` and ``inputs``, the wind it flies in, its ``slots``, the
    Settings ``s`` in force, each kite's (flight state, cue) ``flights``; ``serial``, ``paused``,
    ``resets`` and the ``rate`` (simulated s per wall s) and ``steps`` (steps per wall s) as
    the World counts them."""
    rows = sim.views.Layout(params, st)
    chains = sim.chains(params, st)
    try:
        w_k = np.asarray(wind_model.sample(st.kite_pos, st.time), dtype=float)
    except Exception:
        w_k = np.zeros((len(slots), 3))
    homes = sim.hand_positions(params, s.wind_dir_deg)
    fb = sim.feedback(st, inputs)
    wind_dir = float(wind_model.direction_deg)
    probe = wind_probe_points(st.kite_pos[0], homes[0], wind_dir)
    try:
        probed = np.asarray(wind_model.sample(probe, st.time), dtype=float).reshape(-1, 3)
    except Exception:  # a wind that cannot be sampled there draws no arrows
        probe = probed = np.zeros((0, 3))
    views = []
    for k, sl in enumerate(slots):
        flight, cue = flights[k]
        rel = st.kite_pos[k] - st.hand[k]
        el, az = elevation_azimuth(rel, s.wind_dir_deg)
        views.append(
            KiteView(
                index=k,
                id=sl.id,
                settings=sl.settings,
                kite=sl.kite,
                owner=sl.owner,
                source=source_name(sl.steering()),
                launch=homes[k].copy(),
                pos=st.kite_pos[k].copy(),
                quat=st.kite_quat[k].copy(),
                vel=st.kite_vel[k].copy(),
                hand=st.hand[k].copy(),
                string=rows.string(k),
                tails=rows.tails(k),
                tension=float(st.tension[k]),
                feedback=fb[k].copy(),
                hand_force=st.hand_force[k].copy(),
                aero_force=st.aero_force[k].copy(),
                lift=st.lift[k].copy(),
                string_pull=st.chain_pull[rows.string_chain(k)].copy(),
                alpha=float(st.alpha[k]),
                airspeed=float(st.airspeed[k]),
                bow=float(st.bow[k]),
                area_ratio=float(st.area_ratio[k]),
                line_length=float(st.line_length[k]),
                elevation_deg=el,
                azimuth_deg=az,
                wind_at_kite=w_k[k].copy() if len(w_k) > k else np.zeros(3),
                status=int(st.kite_status[k]),
                outcome=st.outcome(k),
                spar_broken=bool(st.spar_broken[k]),
                spar_stress=float(st.spar_stress[k]),
                crashed=bool(st.crashed[k]),
                touchdowns=int(st.touchdowns[k]),
                landed_at=float(st.landed_at[k]),
                reach_max=float(st.reach_max[k]),
                reach_clamps=int(st.reach_clamps[k]),
                flight=flight,
                cue=cue,
                cut=bool(st.cut_seg[k] >= 0),
                cut_at=float(st.cut_at[k]),
                cut_by=int(st.cut_by[k]) if st.cut_by[k] >= 0 and st.cut_seg[k] >= 0 else None,
                contact_force=float(st.contact_force[k]),
                contact_with=int(st.contact_with[k]) if st.contact_with[k] >= 0 else None,
                wear=rows.wear(k),
                string_pieces=sim.line_pieces(params, st, k),
            )
        )
    return Snapshot(
        t=st.time,
        serial=serial,
        kites=tuple(views),
        params=params,
        node_pos=st.node_pos.copy(),
        chains=chains,
        physics_rate=rate,
        steps_per_s=steps,
        paused=paused,
        settings=s,
        resets=resets,
        wind_dir_deg=wind_dir,
        wind_points=probe,
        wind_at_points=probed,
    )
