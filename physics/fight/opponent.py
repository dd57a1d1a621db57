"""The computer opponent: a controller that climbs, crosses the target's line and saws it.

Pure numerics: :meth:`Controller.act` takes the simulated time and an :class:`Observation` (what a
flyer sees and feels) and returns where the hand should be, (3,) m world frame, and a reel rate,
m/s (> 0 lets line out, docs/conventions.md). No clock, no threads: the same observations give the
same actions for the same seed.

How a flyer cuts another's line (docs/fighting.md): the lines must touch, and then one must slide
over the other under load. Two kites flown side by side in a uniform wind have their lines in
parallel planes; walking one hand past the other flyer only carries one line over (or under) the
other, metres clear of it, unless the line's two ends go round the other line on opposite sides.
The opponent makes sure they do: it walks its hand round the target's flyer. So it

1. **climbs**: lets line out to a fighting length a little longer than the target's and gives its
   kite a few seconds to settle there;
2. **crosses**: walks its hand, low, a couple of metres upwind of the target's hand, across past
   it, downwind (under the target's line there) and back across to its own side, each waypoint
   off by its aim error. Its kite lags behind on its own side, so when the hand comes downwind on
   the far side its line drops onto the target's from above: the lines touch (the contact physics
   stops them passing) and, once the hand is home, its line goes round the target's;
3. **saws** as soon as the lines touch (``contact_force > 0`` from the target), walking on round
   home as it does: *khench*, the line
   drawn in quickly by a stroke and given back, again and again (what pulling the hand back along
   the line does at the crossing); or *dheel*, line let out at ~2 m/s under load. A strength that
   knows both changes move every few seconds. Both run its line through the crossing over one
   spot of the target's line, while its own wear spreads along the line that moves;
4. **recovers**: when contact is lost for a second it walks round again; with its own line cut it
   stops (hand held, no reeling); without a target it goes home and waits.

A known limit: a kite whose line bends round another line flies downwind of the crossing, so its
kite drifts toward the target's and the hook tends to slip over the target's kite within seconds;
the opponent then walks round again.

Strength (:data:`STRENGTHS`) sets how fast it reacts (it re-plans every ``reaction_s``; between
decisions it carries on with its plan), how fast its hand moves, how far its aim is off, and which
sawing moves it knows.

Limits: the hand stays within ``Limits.reach`` m horizontally of the launch point and within
``Limits.z_range`` m of height; the reel rate within ±``Limits.reel_max`` m/s. The defaults are the
app's (``app.world.HAND_REACH``, ``HAND_Z_RANGE``, ``REEL_RATE_MAX``), copied as numbers here since
physics does not import the app; pass the app's own when they differ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from physics import sim, wind

#: Phases of :class:`ControllerState` (``phase``).
CLIMB, CROSS, SAW, IDLE, STOPPED = "climb", "cross", "saw", "idle", "stopped"
PHASES = (CLIMB, CROSS, SAW, IDLE, STOPPED)
#: Sawing moves.
KHENCH, DHEEL = "khench", "dheel"
MOVES = (KHENCH, DHEEL)

# Tactics shared by every strength (m, s, m/s): tuning choices, not measurements.
CLIMB_RATE = 2.0  # m/s line let out while climbing
CLIMB_SETTLE = 3.0  # s the kite is given on its new line before the first crossing
UPWIND = 2.0  # m upwind of the target's hand the hand walks across to the far side
PASS = 3.0  # m past the target's hand (across the wind) the hand walks before turning downwind
UNDER = 2.0  # m downwind of the target's hand the hand walks back, under the target's line
HAND_LOW = 0.5  # m above the lowest hand height it walks at (under the target's line)
ARRIVED = 0.3  # m from a waypoint the hand counts as there
CROSS_WAIT = 4.0  # s at home after a crossing without contact before it tries again
LOST = 1.0  # s without contact before it counts the lines as parted (contact comes and goes)
MOVE_SECONDS = 3.0  # s of one sawing move before a strength that knows two changes to the other
DHEEL_BUDGET = 15.0  # m of line beyond the fighting length a dheel may let out
DECIMATE = 48  # most points of a line the crossing test looks at (lines are nearly straight)


@dataclass(frozen=True)
class Strength:
    """How well the opponent flies (SI units).

    name: "easy", "medium" or "hard". reaction_s: s between decisions (a change in contact is seen
    this late). hand_speed: m/s, the fastest it draws line in a khench (and its hand moves while
    sawing). walk_speed: m/s, the
    fastest it walks (faster than about 2 m/s in a 5 m/s wind and the kite, yanked about,
    overflies and falls out of the sky). aim_error: m,
    standard deviation of the random error of each place it walks to (along and across the wind).
    moves: the sawing moves it uses, in order of preference (``khench``, ``dheel``).
    stroke: m of line one khench draws in. dheel_rate: m/s, line let out in a dheel.
    extra_length: m more line than the target it fights on (its kite flies higher).
    """

    name: str
    reaction_s: float
    hand_speed: float
    walk_speed: float
    aim_error: float
    moves: tuple[str, ...]
    stroke: float = 1.5
    dheel_rate: float = 2.0
    extra_length: float = 3.0

    def __post_init__(self) -> None:
        for f in ("reaction_s", "hand_speed", "walk_speed", "stroke", "dheel_rate"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"Strength.{f} must be a positive number, got {v}")
        if not (math.isfinite(self.aim_error) and self.aim_error >= 0):
            raise ValueError(f"Strength.aim_error must be >= 0 m, got {self.aim_error}")
        if not (math.isfinite(self.extra_length) and self.extra_length >= 0):
            raise ValueError(f"Strength.extra_length must be >= 0 m, got {self.extra_length}")
        if not self.moves or any(m not in MOVES for m in self.moves):
            raise ValueError(f"Strength.moves must be some of {MOVES}, got {self.moves}")


#: The three strengths: easy saws by khench only, slowly and sloppily; hard knows khench and dheel
#: and is quick.
STRENGTHS: dict[str, Strength] = {
    "easy": Strength("easy", 0.8, hand_speed=1.5, walk_speed=1.2, aim_error=1.0, moves=(KHENCH,)),
    "medium": Strength(
        "medium", 0.4, hand_speed=2.0, walk_speed=1.6, aim_error=0.5, moves=(KHENCH, DHEEL)
    ),
    "hard": Strength(
        "hard",
        0.15,
        hand_speed=2.5,
        walk_speed=2.0,
        aim_error=0.2,
        moves=(DHEEL, KHENCH),
        stroke=2.0,
    ),
}


@dataclass(frozen=True)
class Limits:
    """What the flyer may do. reach: m, horizontal radius about the launch point the hand stays
    in (app.world.HAND_REACH). z_range: m, lowest and highest hand height, world z
    (app.world.HAND_Z_RANGE). reel_max: m/s, the fastest reel rate either way
    (app.world.REEL_RATE_MAX). length_range: m, the shortest and longest line
    (app.world.LINE_LENGTH_RANGE)."""

    reach: float = 25.0
    z_range: tuple[float, float] = (0.2, 4.0)
    reel_max: float = 5.0
    length_range: tuple[float, float] = (5.0, 200.0)

    def __post_init__(self) -> None:
        lo, hi = self.z_range
        if not (math.isfinite(self.reach) and self.reach >= 0):
            raise ValueError(f"Limits.reach must be >= 0 m, got {self.reach}")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"Limits.z_range must be (low, high) m, got {self.z_range}")
        if not (math.isfinite(self.reel_max) and self.reel_max >= 0):
            raise ValueError(f"Limits.reel_max must be >= 0 m/s, got {self.reel_max}")
        a, b = self.length_range
        if not (math.isfinite(a) and math.isfinite(b) and 0 < a <= b):
            raise ValueError(f"Limits.length_range must be (short, long) m, got {a, b}")


class Observation(NamedTuple):
    """What the opponent sees and feels at one instant (SI units, world frame).

    hand: (3,) m its hand now. launch: (3,) m its flyer's launch point (the reach is measured
    from it). kite: (3,) m its kite's CG. line: (n, 3) m its line's nodes, hand first.
    line_length: m, the line's rest length now. tension: N at the bridle. wind_dir: (3,) the
    direction the wind blows toward (horizontal unit vector). cut: its own line has been cut.
    target: index of the kite it fights (-1: none). target_kite: (3,) m that kite's CG.
    target_line: (m, 3) m that kite's line (the piece held by its flyer once cut), hand first.
    contact_force: N, the normal force other lines put on its line in the last step.
    contact_with: the kite whose line pressed hardest (-1: none).
    """

    hand: np.ndarray
    launch: np.ndarray
    kite: np.ndarray
    line: np.ndarray
    line_length: float
    tension: float
    wind_dir: np.ndarray
    cut: bool = False
    target: int = -1
    target_kite: np.ndarray = np.full(3, np.nan)
    target_line: np.ndarray = np.zeros((0, 3))
    contact_force: float = 0.0
    contact_with: int = -1


class Crossing(NamedTuple):
    """Where two lines cross seen from above. own, other: fractions (0 at the hand, 1 at the
    kite) along each line's length; gap: m, the own line's height above the other's there;
    point: (3,) m the own line's point there."""

    own: float
    other: float
    gap: float
    point: np.ndarray


@dataclass
class ControllerState:
    """The controller's memory (times in s, positions (3,) m world frame).

    phase: one of PHASES; since: when it began. next_decision: when it next re-plans.
    hand: the hand it last asked for (NaN before the first call). t: the last call's time.
    route: (w, 3) m the waypoints of its walk; leg: the one it heads for (== w: walked).
    fight_length: m, the line it fights on. arrived_at: when it reached the fighting length
    (CLIMB) or the end of its route (CROSS); NaN: not yet. contact_at: when it last saw contact
    with its target (NaN: never). move: the sawing move under way ("" outside SAW); anchor: the
    hand's rest place while sawing; saw_from: when the move began. reel: m/s its reel rate now.
    target: the kite it fights (-1: none).
    """

    phase: str = CLIMB
    since: float = 0.0
    next_decision: float = -math.inf
    hand: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    t: float = math.nan
    route: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    leg: int = 0
    fight_length: float = math.nan
    arrived_at: float = math.nan
    contact_at: float = math.nan
    move: str = ""
    anchor: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    saw_from: float = 0.0
    reel: float = 0.0
    target: int = -1


def _finite(v: np.ndarray) -> bool:
    return bool(np.all(np.isfinite(v)))


def arc_length(line: np.ndarray) -> float:
    """Length m of a polyline (n, 3) m (0 for fewer than two points)."""
    if len(line) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(line, axis=0), axis=1).sum())


def _decimate(line: np.ndarray, most: int = DECIMATE) -> np.ndarray:
    if len(line) <= most:
        return line
    return line[np.unique(np.linspace(0, len(line) - 1, most).round().astype(int))]


def crossings(own: np.ndarray, other: np.ndarray) -> list[Crossing]:
    """Every place polylines ``own`` (n, 3) m and ``other`` (m, 3) m cross seen from above (their
    horizontal projections intersect), nearest the other line's kite first. Each line is looked
    at through at most DECIMATE of its points (a kite line is nearly straight)."""
    a = _decimate(np.asarray(own, dtype=float))
    b = _decimate(np.asarray(other, dtype=float))
    if len(a) < 2 or len(b) < 2 or not (_finite(a) and _finite(b)):
        return []
    p = a[:-1, None, :2]
    r = (a[1:] - a[:-1])[:, None, :2]
    q = b[None, :-1, :2]
    s = (b[1:] - b[:-1])[None, :, :2]
    den = r[..., 0] * s[..., 1] - r[..., 1] * s[..., 0]
    qp = q - p
    safe = np.where(np.abs(den) > 1e-12, den, np.inf)
    u = (qp[..., 0] * s[..., 1] - qp[..., 1] * s[..., 0]) / safe
    v = (qp[..., 0] * r[..., 1] - qp[..., 1] * r[..., 0]) / safe
    hit = np.isfinite(safe) & (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
    la = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(a, axis=0), axis=1))])
    lb = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(b, axis=0), axis=1))])
    out = []
    for i, j in zip(*np.nonzero(hit), strict=True):
        ui, vj = float(u[i, j]), float(v[i, j])
        pa = a[i] + ui * (a[i + 1] - a[i])
        pb = b[j] + vj * (b[j + 1] - b[j])
        fa = (la[i] + ui * (la[i + 1] - la[i])) / max(la[-1], 1e-12)
        fb = (lb[j] + vj * (lb[j + 1] - lb[j])) / max(lb[-1], 1e-12)
        out.append(Crossing(float(fa), float(fb), float(pa[2] - pb[2]), pa))
    return sorted(out, key=lambda c: -c.other)


def clamp_hand(p: np.ndarray, launch: np.ndarray, limits: Limits) -> np.ndarray:
    """``p`` (3,) m brought within ``limits.reach`` m of ``launch`` (3,) m horizontally and within
    ``limits.z_range`` in height (a non-finite ``p`` becomes the launch point)."""
    launch = np.asarray(launch, dtype=float)
    p = np.array(p, dtype=float).reshape(3)
    if not _finite(p):
        p = launch.copy()
    d = p[:2] - launch[:2]
    r = math.hypot(float(d[0]), float(d[1]))
    if r > limits.reach:
        # A hair inside, so that float round-off never puts the result past the limit.
        p[:2] = launch[:2] + d * (limits.reach * (1.0 - 1e-9) / r)
    p[2] = min(max(float(p[2]), limits.z_range[0]), limits.z_range[1])
    return p


class Controller:
    """The computer opponent for one kite.

    strength: a :class:`Strength` or its name in :data:`STRENGTHS`. seed: for its aim errors
    (the same seed and observations give the same actions). limits: what its flyer may do.
    fight_length: m of line to fight on (None: the target's line plus ``extra_length``).

    ``state`` (:class:`ControllerState`) is all it remembers; :meth:`act` is called with
    non-decreasing times.
    """

    def __init__(
        self,
        strength: Strength | str = "medium",
        seed: int = 0,
        limits: Limits | None = None,
        fight_length: float | None = None,
    ) -> None:
        if isinstance(strength, str):
            if strength not in STRENGTHS:
                raise ValueError(f"unknown strength {strength!r}; choose one of {list(STRENGTHS)}")
            strength = STRENGTHS[strength]
        self.strength = strength
        self.limits = limits or Limits()
        self.fixed_length = fight_length
        self.state = ControllerState()
        self._rng = np.random.default_rng(seed)

    # ------------------------------------------------------------------ the loop

    def act(self, t: float, obs: Observation) -> tuple[np.ndarray, float]:
        """Where the hand should be at time ``t`` s, (3,) m world frame, and the reel rate m/s,
        given ``obs``. The hand is within the limits' reach of ``obs.launch`` and height range,
        and moves at most ``hand_speed`` m/s from the last hand asked for; the reel rate is within
        ±``reel_max``. Raises ValueError for a non-finite time or launch point."""
        t = float(t)
        launch = np.asarray(obs.launch, dtype=float).reshape(3)
        if not (math.isfinite(t) and _finite(launch)):
            raise ValueError(f"act needs a finite time and launch point, got t={t}, {launch}")
        st = self.state
        if not _finite(st.hand):
            here = np.asarray(obs.hand, dtype=float).reshape(3)
            st.hand = clamp_hand(here if _finite(here) else launch, launch, self.limits)
            st.t = t
            st.since = t
        dt = max(0.0, t - st.t) if math.isfinite(st.t) else 0.0
        if t >= st.next_decision:
            self._decide(t, obs, launch)
            st.next_decision = t + self.strength.reaction_s
        aim = self._aim(t, obs, launch)
        step = aim - st.hand
        dist = float(np.linalg.norm(step))
        fast = self.strength.hand_speed if st.phase == SAW else self.strength.walk_speed
        most = fast * dt
        if dist > most:
            step *= most / dist
        st.hand = clamp_hand(st.hand + step, launch, self.limits)
        st.t = t
        reel = self._khench_reel(t) if st.phase == SAW and st.move == KHENCH else st.reel
        reel = reel if math.isfinite(reel) else 0.0
        st.reel = min(max(reel, -self.limits.reel_max), self.limits.reel_max)
        return st.hand.copy(), float(st.reel)

    # ------------------------------------------------------------------ decisions

    def _pass_waypoints(self) -> None:
        """Head for the next waypoint once the hand has reached this one (within ARRIVED)."""
        st = self.state
        while st.leg < len(st.route) and np.linalg.norm(st.hand - st.route[st.leg]) < ARRIVED:
            st.leg += 1

    def _enter(self, phase: str, t: float) -> None:
        st = self.state
        st.phase, st.since = phase, t
        st.arrived_at = math.nan
        st.move = ""

    def _in_contact(self, obs: Observation) -> bool:
        return (
            obs.target >= 0
            and obs.contact_with == obs.target
            and math.isfinite(obs.contact_force)
            and obs.contact_force > 0.0
        )

    def _decide(self, t: float, obs: Observation, launch: np.ndarray) -> None:
        """Re-plan from what it sees now (every reaction_s)."""
        st = self.state
        s = self.strength
        if obs.cut:
            if st.phase != STOPPED:
                self._enter(STOPPED, t)
            st.route, st.leg, st.reel = st.hand[None].copy(), 0, 0.0
            return
        target_line = np.asarray(obs.target_line, dtype=float).reshape(-1, 3)
        if not (obs.target >= 0 and len(target_line) >= 2 and _finite(target_line)):
            if st.phase != IDLE:
                self._enter(IDLE, t)
            st.route, st.leg, st.reel = launch[None].copy(), 0, 0.0
            return
        if obs.target != st.target or st.phase == IDLE:
            st.target = obs.target
            self._enter(CLIMB, t)
            st.fight_length = self._fight_length(target_line)
            st.route, st.leg = launch[None].copy(), 0
        contact = self._in_contact(obs)
        if contact:
            st.contact_at = t
        length = float(obs.line_length) if math.isfinite(obs.line_length) else st.fight_length
        if st.phase == CLIMB:
            short = st.fight_length - length
            st.reel = min(CLIMB_RATE, short / s.reaction_s) if short > 0.05 else 0.0
            if short <= 0.05 and not math.isfinite(st.arrived_at):
                st.arrived_at = t
            if math.isfinite(st.arrived_at) and t - st.arrived_at >= CLIMB_SETTLE:
                self._plan_cross(t, obs, launch, target_line)
        elif st.phase == CROSS:
            self._pass_waypoints()
            st.reel = 0.0
            if contact:
                # Saw from the first touch, walking on round (home, under the target's line):
                # only then does its line go round the target's rather than lie across it.
                self._enter(SAW, t)
                st.anchor = st.route[-1].copy() if len(st.route) else st.hand.copy()
                st.saw_from = t
                st.move = self._choose_move(length)
            elif st.leg >= len(st.route):
                if not math.isfinite(st.arrived_at):
                    st.arrived_at = t
                elif t - st.arrived_at > CROSS_WAIT:
                    self._plan_cross(t, obs, launch, target_line)  # missed: round again
        elif st.phase == SAW:
            self._pass_waypoints()
            if not contact and t - st.contact_at > max(s.reaction_s, LOST):
                self._plan_cross(t, obs, launch, target_line)  # parted: round again
                return
            spent = st.move == DHEEL and length >= self._dheel_limit()
            if spent or t - st.saw_from >= MOVE_SECONDS:
                st.move = self._next_move(st.move, length)
                st.saw_from = t
            st.reel = s.dheel_rate if st.move == DHEEL else 0.0

    def _fight_length(self, target_line: np.ndarray) -> float:
        lo, hi = self.limits.length_range
        if self.fixed_length is not None:
            want = float(self.fixed_length)
        else:
            want = arc_length(target_line) + self.strength.extra_length
        return min(max(want, lo), max(lo, hi - DHEEL_BUDGET))

    def _dheel_limit(self) -> float:
        return min(self.state.fight_length + DHEEL_BUDGET, self.limits.length_range[1])

    def _next_move(self, move: str, length: float) -> str:
        """The move after ``move``: the next it knows, round again (a dheel only with line to
        spare)."""
        moves = self.strength.moves
        i = moves.index(move) if move in moves else -1
        for m in moves[i + 1 :] + moves[: i + 1]:
            if m != DHEEL or length < self._dheel_limit() - 0.5:
                return m
        return KHENCH if KHENCH in moves else DHEEL

    def _choose_move(self, length: float) -> str:
        for m in self.strength.moves:
            if m != DHEEL or length < self._dheel_limit() - 0.5:
                return m
        return KHENCH if KHENCH in self.strength.moves else DHEEL

    def _plan_cross(
        self, t: float, obs: Observation, launch: np.ndarray, target_line: np.ndarray
    ) -> None:
        """Walk round the target's flyer, low: upwind of its hand, across past it, downwind (under
        its line) and back across to its own side; each waypoint off by the aim error."""
        st = self.state
        self._enter(CROSS, t)
        w = np.asarray(obs.wind_dir, dtype=float).reshape(3).copy()
        w[2] = 0.0
        n = float(np.linalg.norm(w))
        w = w / n if (math.isfinite(n) and n > 1e-9) else np.array([1.0, 0.0, 0.0])
        across = np.array([-w[1], w[0], 0.0])
        their = target_line[0] - launch
        t_along, t_across = float(np.dot(their, w)), float(np.dot(their, across))
        home = float(np.dot(st.hand - launch, across))
        side = 1.0 if home <= t_across else -1.0  # the target's flyer stands this way
        err = np.clip(self._rng.normal(0.0, 1.0, (4, 2)), -2.0, 2.0) * self.strength.aim_error
        down, up = t_along + UNDER, t_along - UPWIND
        past = t_across + side * PASS
        plan = [(up, home), (up, past), (down, past), (down, home)]
        z = self.limits.z_range[0] + HAND_LOW
        route = np.array(
            [
                launch + w * (a + e[0]) + across * (c + e[1])
                for (a, c), e in zip(plan, err, strict=True)
            ]
        )
        route[:, 2] = z
        st.route = np.array([clamp_hand(p, launch, self.limits) for p in route])
        st.leg = 0

    # ------------------------------------------------------------------ motion

    def _khench_reel(self, t: float) -> float:
        """m/s of a khench: the line drawn in by ``stroke`` m, fastest at ``hand_speed``, and
        given back, again and again. Drawing line in at the hand is what pulling the hand back
        along its line does to the line at the crossing, without lifting it off the target's
        line as a pull across the wind would; the stroke is smooth (a sine), since reversing in
        one step would snatch the line."""
        s = self.strength
        omega = 2.0 * s.hand_speed / s.stroke
        return -s.hand_speed * math.sin(omega * (t - self.state.saw_from))

    def _aim(self, t: float, obs: Observation, launch: np.ndarray) -> np.ndarray:
        """Where the hand heads now: its route's next waypoint, or where it saws from."""
        st = self.state
        if st.phase == SAW:
            return st.route[st.leg] if st.leg < len(st.route) else st.anchor
        if len(st.route):
            return st.route[min(st.leg, len(st.route) - 1)]
        return launch


def observe(
    params: sim.SimParams,
    state: sim.SimState,
    k: int,
    target: int = -1,
    wind_dir_deg: float = 0.0,
) -> Observation:
    """Kite ``k``'s :class:`Observation` of a simulated sky (``state`` of ``params``), fighting
    kite ``target`` (-1: none), in a wind blowing toward ``wind_dir_deg`` deg."""
    has = 0 <= target < len(params.kites) and target != k
    return Observation(
        hand=state.hand[k].copy(),
        launch=sim.hand_positions(params, wind_dir_deg)[k],
        kite=state.kite_pos[k].copy(),
        line=sim.line_pieces(params, state, k)[0],
        line_length=float(state.line_length[k]),
        tension=float(state.tension[k]),
        wind_dir=wind.direction_vector(wind_dir_deg),
        cut=state.line_cut(k),
        target=target if has else -1,
        target_kite=state.kite_pos[target].copy() if has else np.full(3, np.nan),
        target_line=sim.line_pieces(params, state, target)[0] if has else np.zeros((0, 3)),
        contact_force=float(state.contact_force[k]),
        contact_with=int(state.contact_with[k]),
    )
