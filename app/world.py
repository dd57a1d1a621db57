"""The shared world: one simulated sky with any number of kites, stepped in its own thread at a
fixed dt, paced to real time.

Nothing here knows about viser. The GUI, the hand markers, a script or a device daemon talk to the
world only through :class:`World`'s methods, which *queue* a change; the physics thread applies
queued changes at the next block boundary, so the physics never sees a half-made change and no
callback ever runs inside a step. Readers take :meth:`World.snapshot`, an immutable copy of the
state made after each block of steps (``snapshot.kites`` has one :class:`KiteView` per kite; the
snapshot's own kite fields are kite 0's, the single-kite API).

Time: the physics advances in blocks of ``block_s`` simulated seconds (``block_s / dt`` steps per
compiled call). The thread keeps ``simulated time = speed × wall time`` (speed 1 = real time, 0.1
= slow motion for teaching); when it falls behind by more than ``max_lag_s`` it drops the debt
rather than racing to catch up (a paused debugger or a swamped machine must not make the kite
fast-forward).

Kites: each kite is a slot with its own :class:`KiteSettings` (preset, tails, line length, βF,
painting), launch point (flyers stand ``LAUNCH_SPACING`` apart across the wind), owner (a browser's
client id or None) and input source. Adding, removing or relaunching one kite rebuilds the
physics parameters and carries every other kite's rows (rigid state, string and tail nodes, line
length, outcomes) over unchanged, so the others fly on without a jump.

Inputs: every kite is steered by one :class:`InputSource` (the browser's :class:`HandMarker` by
default; :class:`ScriptedSource` for tests and examples; a device daemon later). A source gives a
hand target (3,) m and optionally a reel rate m/s once per block, and receives its kite's
per-step hand force at the physics rate (``physics.sim.Trace``). Only the kite's owner may move
its marker, tug or reel it; a kite bound to another source ignores the marker.

Outcomes: every kite has a flight state (``KiteView.flight``: flying, launching, crashed, stalled,
overpowered or tumbled, from ``physics.states.classify``) and a cue, a short "why" for a teacher.
A kite coming down on the ground (crashed) or tumbling is announced once each time, with its cue
(``on_event("kite", "kite 2 crashed: Not enough wind: …")``). A kite on the ground flies off again
when its lift and the line's pull allow (a tug helps); :meth:`World.relaunch` puts it back up at
once. A tumbled kite (``physics.sim.KITE_TUMBLED``: the physics freezes it, the others fly on) is
relaunched ``RELAUNCH_PAUSE`` simulated seconds later (or at once on Reset); a broken spar is
announced once per launch. After any (re)launch the read-outs are the physics' forces for the
launch state (``physics.sim.evaluate``), paused or not.

Failure: the physics thread never dies silently. Any exception in its loop is reported to every
viewer (``on_event("reset", …)``) and the sky is rebuilt from the last settings that worked.
Settings are validated in the caller's thread (a dt beyond ``physics.sim.dt_bound`` raises
ValueError naming the bound) and applied to a copy first: a change the physics refuses is never
committed.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from physics import limits, shapes, sim, states, wind
from physics.fight import materials
from physics.message import Message
from physics.sim import carry

# Limits every setter clamps to (SI units). A value outside is clamped, never refused, so a GUI
# at its extremes always gives the physics something it accepts (dt is the exception: a dt the
# physics cannot run is refused with the bound).
# The ranges are the one limits table's (physics.limits).
WIND_SPEED_RANGE = limits.get("wind_speed").range  # m/s
GUST_RANGE = limits.get("gust_intensity").range  # σ/U
BETA_F_RANGE = limits.get("beta_f").range
LINE_LENGTH_RANGE = limits.get("line_length").range  # m (physics.sim.LineParams limits)
SPEED_RANGE = limits.get("sim_speed").range  # simulated seconds per wall second
DT_MIN = 1e-4  # s; a smaller dt is clamped up (the physics could not keep real time)
REEL_RATE_MAX = 5.0  # m/s, how fast the line follows a new target length
HAND_REACH = 25.0  # m, the hand stays within this horizontal radius of its launch point
# m, a flyer's hand height above z = 0 (a stool to a raised arm)
HAND_Z_RANGE = limits.get("hand_height").range
TUG_DISTANCE = 1.0  # m, how far a quick tug moves the hand upwind
TUG_SECONDS = 0.4  # s, out and back
RUNAWAY_DISTANCE = 1.0e4  # m: a kite further than this from its flyer counts as diverged
MAX_KITES = 8  # kites in one sky (each costs physics time and a GLB per browser)
LAUNCH_SPACING = 10.0  # m between flyers across the wind
RELAUNCH_PAUSE = 3.0  # s simulated between a kite tumbling and its relaunch
REARM_SECONDS = 1.0  # s simulated in the air before a kite's next crash is announced again
APPLY_TIMEOUT = 10.0  # s a caller waits for the physics thread to add or remove a kite

#: Settings that belong to one kite (KiteSettings); the rest of Settings is sky-wide.
KITE_FIELDS = ("kite", "tails", "line_length", "beta_f")


def wind_models() -> list[str]:
    """Wind models this installation can run (``fluid`` when ``physics.wind.fluid`` imports)."""
    out = ["uniform", "log"]
    try:
        from physics.wind import fluid  # noqa: F401
    except Exception:
        return out
    return [*out, "fluid"]


def gusts_available() -> bool:
    """Whether ``physics.wind.gusts`` (seeded turbulence) is installed."""
    try:
        from physics.wind import gusts  # noqa: F401
    except Exception:
        return False
    return True


def terrain_names() -> list[str]:
    """Named terrains (``physics.terrain.SHAPES``), or just ``flat`` without that module."""
    try:
        from physics import terrain
    except Exception:
        return ["flat"]
    names = list(getattr(terrain, "SHAPES", {"flat": None}))
    return sorted(names, key=lambda n: (n != "flat", n))


@dataclass(frozen=True)
class Settings:
    """Everything a player or teacher can change. Units SI except the ``*_deg`` angle.

    Sky-wide: wind_speed: m/s. wind_dir_deg: deg from +X toward +Y. gust_intensity: σ/U (0 =
    steady). wind_model: ``uniform``, ``log`` or ``fluid``. terrain: terrain name (shapes the
    fluid wind; drawn always). grid: fluid cells per axis. speed: simulated s per wall s.
    dt: physics step, s (within ``physics.sim.dt_bound`` of every kite). seed: gust seed.

    Kite 0's (the single-kite API; every kite has its own :class:`KiteSettings`): kite: preset
    name or .toml path. tails: fly with the preset's tails. line_length: m (target; the line reels
    toward it). beta_f: force-feedback gain βF. ``World.settings`` reports kite 0's current values
    here.
    """

    kite: str = "rectangular"
    tails: bool = True
    line_length: float = 30.0
    wind_speed: float = 5.0
    wind_dir_deg: float = 0.0
    gust_intensity: float = 0.0
    wind_model: str = "uniform"
    terrain: str = "flat"
    grid: int = 16
    beta_f: float = 1.0
    speed: float = 1.0
    dt: float = 1e-3
    seed: int = 0


@dataclass(frozen=True)
class KiteSettings:
    """One kite's settings. kite: preset name or .toml path. tails: fly with the preset's tails.
    line_length: m, the target the line reels toward. beta_f: force-feedback gain βF (0–2).
    design: painting name for the scene ("" = the scene's default). line_material: what its line
    is made of (physics.fight.materials: strength, abrasiveness, friction)."""

    kite: str = "rectangular"
    tails: bool = True
    line_length: float = 30.0
    beta_f: float = 1.0
    design: str = ""
    line_material: str = "braided polyester"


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


def elevation_azimuth(rel: np.ndarray, wind_dir_deg: float) -> tuple[float, float]:
    """Elevation and azimuth (deg) of the hand→kite vector ``rel`` (3,) m (docs/conventions.md);
    the formula of ``physics.flight._elevation_azimuth``."""
    a = math.radians(wind_dir_deg)
    along = rel[0] * math.cos(a) + rel[1] * math.sin(a)
    across = -rel[0] * math.sin(a) + rel[1] * math.cos(a)
    el = math.degrees(math.atan2(rel[2], math.hypot(along, across)))
    az = math.degrees(math.atan2(across, along))
    return el, az


def _clamp(v: float, lo_hi: tuple[float, float], what: str) -> float:
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(
            Message("world.finite", "{what} must be a finite number, got {got}", what=what, got=v)
        )
    return min(max(v, lo_hi[0]), lo_hi[1])


# ----------------------------------------------------------------------------- input sources


@runtime_checkable
class InputSource(Protocol):
    """What steers one kite. Called on the physics thread once per block (keep it quick).

    hand_target(t): where the hand should be at simulated time ``t`` s (the block's end), (3,) m
        world frame, or None to keep it where it is. The world clamps it to the flyer's reach.
    reel_rate(t, line_length): m/s (> 0 lets line out) for the block ending at ``t``, given the
        line's current rest length m; None lets the kite's line-length target govern.
    on_feedback(t, hand_force, tension): the block's per-step rows at the physics rate: t (n,) s,
        hand_force (n, 3) N the string's pull on the hand, tension (n,) N at the bridle.

    A source may also have ``on_line_end(end, kite, kite_id, wind_dir_deg)``: after each block,
    the line's first segment (physics.sim.LineEnd), the kite's index and stable id, and the wind
    direction (deg) — what a haptic device renders between blocks (app.device.hub).
    """

    def hand_target(self, t: float) -> np.ndarray | None: ...

    def reel_rate(self, t: float, line_length: float) -> float | None: ...

    def on_feedback(self, t: np.ndarray, hand_force: np.ndarray, tension: np.ndarray) -> None: ...


class HandMarker:
    """The browser's hand marker: a target set by :meth:`World.set_hand` (the default source of
    every kite). Thread-safe."""

    name = "hand marker"

    def __init__(self, target: np.ndarray | None = None) -> None:
        self._lock = threading.Lock()
        self._target = None if target is None else np.array(target, dtype=float)

    def set(self, position: np.ndarray) -> None:
        with self._lock:
            self._target = np.array(position, dtype=float)

    def hand_target(self, t: float) -> np.ndarray | None:
        with self._lock:
            return self._target

    def reel_rate(self, t: float, line_length: float) -> float | None:
        return None

    def on_feedback(self, t: np.ndarray, hand_force: np.ndarray, tension: np.ndarray) -> None:
        pass


class ScriptedSource:
    """A source from functions of simulated time, for tests and examples.

    hand: t s → (3,) m hand position. reel: t s → m/s, or None (the line target governs).
    Keeps every feedback row it receives: ``t`` (n,) s, ``hand_force`` (n, 3) N, ``tension`` (n,)
    N (at most ``keep`` rows, the latest).
    """

    name = "script"

    def __init__(
        self,
        hand: Callable[[float], Any],
        reel: Callable[[float], float] | None = None,
        keep: int = 200_000,
    ) -> None:
        self._hand = hand
        self._reel = reel
        self._keep = int(keep)
        self._lock = threading.Lock()
        self._rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.blocks = 0

    def hand_target(self, t: float) -> np.ndarray | None:
        return np.asarray(self._hand(t), dtype=float).reshape(3)

    def reel_rate(self, t: float, line_length: float) -> float | None:
        return None if self._reel is None else float(self._reel(t))

    def on_feedback(self, t: np.ndarray, hand_force: np.ndarray, tension: np.ndarray) -> None:
        with self._lock:
            self._rows.append((t, hand_force, tension))
            self.blocks += 1
            while sum(len(r[0]) for r in self._rows) > self._keep and len(self._rows) > 1:
                self._rows.pop(0)

    def feedback(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All kept rows: t (n,) s, hand_force (n, 3) N, tension (n,) N."""
        with self._lock:
            rows = list(self._rows)
        if not rows:
            return np.zeros(0), np.zeros((0, 3)), np.zeros(0)
        return (
            np.concatenate([r[0] for r in rows]),
            np.concatenate([r[1] for r in rows]),
            np.concatenate([r[2] for r in rows]),
        )


def _source_name(source: Any) -> str:
    return str(getattr(source, "name", type(source).__name__))


def _flyer(client_id: int | None) -> Message:
    """Who flies a kite, in a refusal: "browser N" (a client id) or "nobody"."""
    if client_id is None:
        return Message("world.nobody", "nobody")
    return Message("world.browser", "browser {n}", n=client_id)  # app.i18n.errors.BROWSER


_WHAT = {
    "wind_speed": Message("world.what.wind_speed", "wind speed (m/s)"),
    "gust_intensity": Message("world.what.gust_intensity", "gust intensity"),
    "beta_f": Message("world.what.beta_f", "βF"),
    "line_length": Message("world.what.line_length", "line length (m)"),
    "speed": Message("world.what.speed", "simulation speed"),
    "wind_dir_deg": Message("world.what.wind_dir_deg", "wind direction (deg)"),
}
"""A clamped setting's words in a refusal ("wind speed (m/s)"), said in a browser's language."""


# ----------------------------------------------------------------------------- kite slots


@dataclass
class _Tug:
    start: float  # s simulated
    direction: np.ndarray  # (3,) unit, upwind


@dataclass
class _Slot:
    """One kite of the sky (touched by the physics thread; owner and source also by callers
    under the world's lock)."""

    id: int
    settings: KiteSettings
    kite: shapes.KiteParams  # the flown params (tails removed if off)
    launch: tuple[float, float]  # (x, y) m of the flyer
    owner: int | None = None
    marker: HandMarker = field(default_factory=HandMarker)
    source: Any = None  # InputSource; the marker when None
    tug: _Tug | None = None
    told: set[str] = field(default_factory=set)  # outcomes already announced this launch
    relaunch_at: float | None = None  # s simulated
    launched_at: float = 0.0  # s simulated, its last (re)launch
    flight: str = states.LAUNCHING  # its flight state at the last block (physics.states)
    cue: str = ""
    airborne_since: float | None = 0.0  # s simulated; None while it is down

    def steering(self) -> Any:
        return self.marker if self.source is None else self.source


def _kite_params(ks: KiteSettings) -> shapes.KiteParams:
    k = shapes.load(ks.kite)
    return k if ks.tails else dataclasses.replace(k, tails=())


def _tails_removed(sl: _Slot) -> bool:
    """Whether the kite was made with tails and flies without them."""
    return not sl.settings.tails and bool(_has_tails(sl.settings.kite))


@functools.lru_cache(maxsize=64)
def _has_tails(preset: str) -> bool:
    return bool(shapes.load(preset).tails)


@dataclass
class _Op:
    """A structural change run on the physics thread; the caller may wait for it."""

    fn: Callable[[], Any]
    done: threading.Event = field(default_factory=threading.Event)
    result: Any = None
    error: BaseException | None = None

    def run(self) -> None:
        try:
            self.result = self.fn()
        except BaseException as e:  # handed back to the caller
            self.error = e
        finally:
            self.done.set()


@dataclass
class _Pending:
    """Changes queued by callers, applied by the physics thread at the next block boundary."""

    settings: dict[str, Any] = field(default_factory=dict)  # sky-wide
    kites: dict[int, dict[str, Any]] = field(default_factory=dict)  # slot id -> KiteSettings
    ops: list[_Op] = field(default_factory=list)
    reset: bool = False
    steps: int = 0  # single-step blocks requested while paused
    tugs: set[int] = field(default_factory=set)  # slot ids
    wind: wind.Wind | None = None  # a wind model built off the physics thread
    wind_for: Settings | None = None


class World:
    """One shared sky with one or more kites, stepped by a background thread.

    settings: the initial Settings (validated: an unknown kite raises ValueError here); its kite
        fields make kite 0.
    block_s: s of simulated time per compiled call (rounded to a whole number of dt, see
        :meth:`block_span`; 8 ms = 125 blocks per simulated second by default).
    on_event: called as ``on_event(kind, message)`` from the physics thread for things every viewer
        should be told about (kind: ``"reset"``, ``"error"``, ``"info"``, ``"kite"`` for one
        kite's news: tumbled, spar broken, relaunched); keep it quick.

    Kites are addressed by index (``kite_index``, 0 = the first); ``by`` is the client id of the
    browser asking (None = the server itself, which always may). Thread safety: every public
    method may be called from any thread.
    """

    def __init__(
        self,
        settings: Settings | None = None,
        block_s: float = 0.008,
        on_event: Callable[[str, str], None] | None = None,
    ) -> None:
        s = settings or Settings()
        self.block_s = float(block_s)
        self._on_event = on_event or (lambda kind, msg: None)
        self._lock = threading.RLock()
        self._pending = _Pending()
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._paused = False
        self._thread: threading.Thread | None = None
        self._resets = 0
        self._serial = 0
        self._next_id = 0
        self._rate_window: deque[tuple[float, float, int]] = deque(maxlen=240)
        self._wind_building = False
        #: The settings key of the last wind build started: only it may land (an earlier build
        #: finishing after it would otherwise replace it in the pending queue, for good).
        self._wind_want: Settings | None = None
        self.failures = 0  # exceptions the physics thread recovered from
        self.state: sim.SimState  # set by _relaunch
        self.params: sim.SimParams
        self.inputs: sim.Inputs
        ks = KiteSettings(s.kite, s.tails, s.line_length, s.beta_f)
        self._slots: list[_Slot] = [self._new_slot(ks, (0.0, 0.0))]
        self._settings = s
        self.wind = self._make_wind(s)
        self._relaunch(self._slots, {}, s)  # raises on a bad kite or dt, before any thread
        self._good = self._config()
        self._snapshot = self._make_snapshot(0.0, 0.0)

    # ------------------------------------------------------------------ construction

    def _new_slot(self, ks: KiteSettings, launch: tuple[float, float]) -> _Slot:
        slot = _Slot(id=self._next_id, settings=ks, kite=_kite_params(ks), launch=launch)
        self._next_id += 1
        return slot

    def _make_wind(self, s: Settings) -> wind.Wind:
        gust = s.gust_intensity if gusts_available() else 0.0
        return wind.make(
            s.wind_model,
            speed=s.wind_speed,
            direction_deg=s.wind_dir_deg,
            terrain=s.terrain,
            grid=s.grid,
            line_length=max(s.line_length, 30.0),
            gust_intensity=gust,
            seed=s.seed,
        )

    @staticmethod
    def heightfield_for(s: Settings) -> Any:
        """The ground for settings ``s`` (physics.terrain.Heightfield), None for flat ground.

        The same heightfield the fluid wind is built over (its domain follows the line length and
        grid), so the drawn ground, the ground contact and the wind agree.
        """
        if s.terrain == "flat":
            return None
        from physics import terrain
        from physics.wind import fluid

        dom = fluid.domain_for_line(max(s.line_length, 30.0), s.grid)
        return terrain.make(s.terrain, dom.extent_xy)

    def _sim_params(
        self,
        kites: list[shapes.KiteParams],
        slots: list[_Slot],
        s: Settings,
        ground: Any = None,
        lengths: dict[int, float] | None = None,
    ) -> sim.SimParams:
        """lengths: slot id -> m, the line a kite is launched on (default: its target length)."""
        hf, heading = ground if ground is not None else (self.heightfield, self.terrain_heading)
        at = {sl.id: sl.settings.line_length for sl in slots} | (lengths or {})
        return sim.SimParams(
            kites=tuple(kites),
            line=sim.LineParams.of_material(
                slots[0].settings.line_material, length=at[slots[0].id]
            ),
            lines=tuple(
                sim.LineParams.of_material(sl.settings.line_material, length=at[sl.id])
                for sl in slots
            ),
            hands=tuple(sl.launch for sl in slots),
            terrain=hf,
            terrain_heading_deg=heading,
        )

    def _relaunch(
        self,
        slots: list[_Slot],
        keep: dict[int, int],
        s: Settings,
        lengths: dict[int, float] | None = None,
        keep_clock: bool = False,
    ) -> None:
        """Make ``slots`` the sky: new SimParams, kites ``keep`` (new index -> old index) carried
        over from the current state, the others launched afresh (on ``lengths[slot id]`` m of
        line if given, else their target length) with the physics' forces of their launch state
        (sim.evaluate), so a paused sky shows them too. The clock restarts at 0 when no kite is
        kept, unless ``keep_clock``. Nothing is committed unless the physics accepts the
        parameters (check_dt)."""
        ground = self._ground(s)
        params = self._sim_params([sl.kite for sl in slots], slots, s, ground, lengths)
        sim.check_dt(params, s.dt)
        state = sim.initial_state(params, s.wind_dir_deg)
        old_inputs = getattr(self, "inputs", None)
        old = getattr(self, "state", None)
        if keep and old is not None:
            carry.carry_over(self.params, old, params, state, keep)
        elif keep_clock and old is not None:
            state.t[:] = old.t
        fresh = [b for b in range(len(slots)) if b not in keep]
        for b in fresh:  # a hand launch is never square to the wind (sim.HAND_LAUNCH_TILT_DEG)
            sim.tilt(state, b, sim.HAND_LAUNCH_TILT_DEG)
        if fresh:
            sim.evaluate(params, state, self.wind, fresh)
        inputs = sim.Inputs.hold(state)
        for b, sl in enumerate(slots):
            inputs.beta_f[b] = sl.settings.beta_f
            if b in keep and old_inputs is not None:
                inputs.hand[b] = old_inputs.hand[keep[b]]
            else:
                sl.marker.set(state.hand[b])
                sl.tug = None
                sl.told = set()
                sl.relaunch_at = None
                sl.launched_at = state.time
                sl.flight, sl.cue = states.LAUNCHING, ""
                sl.airborne_since = state.time
        with self._lock:
            self.heightfield, self.terrain_heading = ground
            self.params = params
            self.state = state
            self.inputs = inputs
            self._slots = slots
            self.kite = slots[0].kite
            self._settings = self._mirror(s, slots)

    @staticmethod
    def _mirror(s: Settings, slots: list[_Slot]) -> Settings:
        """``s`` with kite 0's settings in its kite fields."""
        k0 = slots[0].settings
        return dataclasses.replace(
            s, kite=k0.kite, tails=k0.tails, line_length=k0.line_length, beta_f=k0.beta_f
        )

    def _config(self) -> tuple[Settings, list[tuple[int, KiteSettings, tuple[float, float]]]]:
        return self._settings, [(sl.id, sl.settings, sl.launch) for sl in self._slots]

    # ------------------------------------------------------------------ public API (any thread)

    @property
    def settings(self) -> Settings:
        """The sky's settings (kite fields: kite 0's)."""
        with self._lock:
            return self._settings

    @property
    def n_kites(self) -> int:
        with self._lock:
            return len(self._slots)

    def kite_settings(self, kite_index: int = 0) -> KiteSettings:
        with self._lock:
            return self._slot(kite_index).settings

    def _slot(self, kite_index: int) -> _Slot:
        slots = self._slots
        if not (isinstance(kite_index, int | np.integer) and 0 <= kite_index < len(slots)):
            raise ValueError(
                Message(
                    "world.no_kite",
                    "there is no kite {index} (the sky has {n})",
                    index=kite_index,
                    n=len(slots),
                )
            )
        return slots[int(kite_index)]

    def _clean(self, changes: dict[str, Any]) -> dict[str, Any]:
        names = {f.name for f in dataclasses.fields(Settings)} | {"design", "line_material"}
        clean: dict[str, Any] = {}
        for k, v in changes.items():
            if k not in names:
                raise ValueError(Message("world.setting", "unknown setting {name!r}", name=k))
            if k == "wind_speed":
                v = _clamp(v, WIND_SPEED_RANGE, _WHAT[k])
            elif k == "gust_intensity":
                v = _clamp(v, GUST_RANGE, _WHAT[k])
            elif k == "beta_f":
                v = _clamp(v, BETA_F_RANGE, _WHAT[k])
            elif k == "line_length":
                v = _clamp(v, LINE_LENGTH_RANGE, _WHAT[k])
            elif k == "speed":
                v = _clamp(v, SPEED_RANGE, _WHAT[k])
            elif k == "wind_dir_deg":
                v = _clamp(v, limits.get("wind_dir_deg").range, _WHAT[k])
            elif k == "wind_model" and v not in wind_models():
                raise ValueError(
                    Message(
                        "world.wind_model",
                        "wind model {model!r} is not available here: {models}",
                        model=v,
                        models=wind_models(),
                    )
                )
            elif k == "kite":
                shapes.load(v)  # validate now; the message names the problem
            elif k == "terrain" and v not in terrain_names():
                raise ValueError(
                    Message(
                        "world.terrain",
                        "unknown terrain {terrain!r}; choose one of {terrains}",
                        terrain=v,
                        terrains=terrain_names(),
                    )
                )
            elif k == "grid" and v not in (16, 32, 64):
                raise ValueError(
                    Message(
                        "world.grid", "fluid grid must be 16, 32 or 64 cells, got {got!r}", got=v
                    )
                )
            elif k == "dt":
                v = float(v)
                if not (math.isfinite(v) and v > 0):
                    raise ValueError(
                        Message(
                            "world.dt", "dt must be a positive number of seconds, got {got}", got=v
                        )
                    )
                v = max(v, DT_MIN)
            elif k == "tails":
                v = bool(v)
            elif k == "design":
                v = str(v)
            elif k == "line_material":
                v = materials.get(str(v)).name  # the message names the choices
            clean[k] = v
        return clean

    def _prospective(
        self,
        sky: dict[str, Any],
        kite_changes: dict[int, dict[str, Any]],
        extra: KiteSettings | None = None,
    ) -> None:
        """Check that the sky with queued changes plus ``sky`` / ``kite_changes`` (slot id ->
        changes), and an ``extra`` kite, is one the physics accepts (raises ValueError)."""
        with self._lock:
            s = dataclasses.replace(self._settings, **self._pending.settings, **sky)
            slots = list(self._slots)
            pend = {i: dict(c) for i, c in self._pending.kites.items()}
        kites, fake = [], []
        for sl in slots:
            ch = {**pend.get(sl.id, {}), **kite_changes.get(sl.id, {})}
            ks = dataclasses.replace(sl.settings, **ch) if ch else sl.settings
            kites.append(sl.kite if ks == sl.settings else _kite_params(ks))
            fake.append(dataclasses.replace(sl, settings=ks))
        if extra is not None:
            kites.append(_kite_params(extra))
            fake.append(dataclasses.replace(fake[0], settings=extra, launch=(0.0, 1e3)))
        sim.check_dt(self._sim_params(kites, fake, s), s.dt)

    def configure(
        self, kite_index: int | None = None, by: int | None = None, **changes: Any
    ) -> None:
        """Queue new settings (the names of :class:`Settings`, plus ``design``); numbers are
        clamped to their ranges. Kite settings (kite, tails, line_length, beta_f, design) go to
        kite ``kite_index`` (default 0), the rest to the sky. Raises ValueError at once, in the
        caller's thread, for an unknown name, a non-finite number, an unknown kite or wind model,
        or a dt beyond the physics' stability bound for these kites (the message names it);
        PermissionError if ``by`` (a client id) does not own that kite and asks to change it."""
        clean = self._clean(changes)
        kite = {k: v for k, v in clean.items() if k in (*KITE_FIELDS, "design", "line_material")}
        sky = {k: v for k, v in clean.items() if k not in kite}
        with self._lock:
            slot = self._slot(0 if kite_index is None else kite_index)
            if kite and by is not None and slot.owner != by:
                raise PermissionError(
                    Message(
                        "world.not_yours",
                        "kite {index} is not yours to change",
                        index=kite_index or 0,
                    )
                )
            sid = slot.id
        if "dt" in sky or "kite" in kite or "tails" in kite:
            self._prospective(sky, {sid: kite})
        with self._lock:
            self._pending.settings.update(sky)
            if kite:
                self._pending.kites.setdefault(sid, {}).update(kite)
        self._wake.set()

    def _may_steer(self, slot: _Slot, index: int, by: int | None) -> None:
        if by is not None and slot.owner != by:
            raise PermissionError(
                Message(
                    "world.flown_by",
                    "kite {index} is flown by {who}, not by you",
                    index=index,
                    who=_flyer(slot.owner),
                )
            )

    def set_hand(
        self,
        position: np.ndarray | tuple[float, float, float],
        kite_index: int = 0,
        by: int | None = None,
    ) -> None:
        """Move kite ``kite_index``'s hand marker to ``position`` (3,) m, world frame; clamped to
        the flyer's reach. PermissionError if ``by`` does not own the kite or another source
        steers it."""
        p = np.asarray(position, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)):
            raise ValueError(
                Message("world.hand", "hand position must be finite, got {got}", got=p)
            )
        with self._lock:
            slot = self._slot(kite_index)
            self._may_steer(slot, kite_index, by)
            if slot.source is not None:
                raise PermissionError(
                    Message(
                        "world.steered",
                        "kite {index} is steered by its {source}",
                        index=kite_index,
                        source=_source_name(slot.source),
                    )
                )
            slot.marker.set(self._reach(p, slot.launch))
        self._wake.set()

    @staticmethod
    def _reach(p: np.ndarray, launch: tuple[float, float]) -> np.ndarray:
        p = np.array(p, dtype=float)
        d = p[:2] - np.asarray(launch)
        r = math.hypot(d[0], d[1])
        if r > HAND_REACH:
            p[:2] = np.asarray(launch) + d * (HAND_REACH / r)
        p[2] = min(max(p[2], HAND_Z_RANGE[0]), HAND_Z_RANGE[1])
        return p

    def reel(self, metres: float, kite_index: int = 0, by: int | None = None) -> None:
        """Let out (> 0) or reel in (< 0) ``metres`` of kite ``kite_index``'s line: moves its
        target line length."""
        with self._lock:
            slot = self._slot(kite_index)
            self._may_steer(slot, kite_index, by)
            cur = self._pending.kites.get(slot.id, {}).get("line_length", slot.settings.line_length)
        self.configure(kite_index=kite_index, line_length=float(cur) + float(metres))

    def tug(self, kite_index: int = 0, by: int | None = None) -> None:
        """A quick tug: the hand moves TUG_DISTANCE upwind and back over TUG_SECONDS."""
        with self._lock:
            slot = self._slot(kite_index)
            self._may_steer(slot, kite_index, by)
            self._pending.tugs.add(slot.id)
        self._wake.set()

    def relaunch(self, kite_index: int = 0, by: int | None = None) -> None:
        """Put kite ``kite_index`` back up, as a flyer relaunches a kite that came down: at its
        launch attitude, downwind of its flyer on a taut line of its current length, at rest
        (the flyer's hand goes back home); the other kites fly on untouched. PermissionError if
        ``by`` does not own the kite (as :meth:`tug`)."""
        with self._lock:
            slot = self._slot(kite_index)
            self._may_steer(slot, kite_index, by)
            sid = slot.id

        def op() -> None:
            k = next((i for i, sl in enumerate(self._slots) if sl.id == sid), None)
            if k is None:
                return  # removed meanwhile
            self._relaunch_ids({sid}, {sid: float(self.state.line_length[k])})
            self._on_event("kite", f"kite {k} relaunched")
            self._publish_idle()

        self._submit(op, wait=False)

    def reset(self, kite_index: int | None = None) -> None:
        """Relaunch every kite with the current settings (or only kite ``kite_index``)."""
        if kite_index is None:
            with self._lock:
                self._pending.reset = True
            self._wake.set()
            return
        with self._lock:
            sid = self._slot(kite_index).id
        self._submit(lambda: self._relaunch_ids({sid}), wait=False)

    def pause(self, paused: bool = True) -> None:
        with self._lock:
            self._paused = bool(paused)
        self._wake.set()

    @property
    def paused(self) -> bool:
        with self._lock:
            return self._paused

    def single_step(self, blocks: int = 1) -> None:
        """While paused, advance by ``blocks`` blocks (``block_s`` each)."""
        with self._lock:
            self._pending.steps += max(1, int(blocks))
        self._wake.set()

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    def block_span(self) -> float:
        """Simulated seconds one block advances: a whole number of dt."""
        dt = self.settings.dt
        return max(1, round(self.block_s / dt)) * dt

    def hand_home(self, kite_index: int = 0) -> np.ndarray:
        """The launch position of kite ``kite_index``'s hand (3,) m."""
        with self._lock:
            return sim.hand_positions(self.params, self._settings.wind_dir_deg)[kite_index].copy()

    # -- kites

    def add_kite(
        self,
        preset: str = "rectangular",
        line_length: float = 30.0,
        owner: int | None = None,
        tails: bool = True,
        beta_f: float = 1.0,
        design: str = "",
        line_material: str = "braided polyester",
    ) -> int:
        """Launch one more kite; returns its index. Its flyer stands LAUNCH_SPACING m from the
        others across the wind (the nearest free place). The other kites fly on undisturbed.
        Raises ValueError for a bad preset, a full sky (MAX_KITES) or a dt the new kite cannot
        run at."""
        c = self._clean(
            {
                "kite": preset,
                "line_length": line_length,
                "beta_f": beta_f,
                "tails": tails,
                "line_material": line_material,
            }
        )
        ks = KiteSettings(
            c["kite"], c["tails"], c["line_length"], c["beta_f"], str(design), c["line_material"]
        )
        full = Message("world.full", "the sky holds at most {most} kites", most=MAX_KITES)
        if self.n_kites >= MAX_KITES:
            raise ValueError(full)
        self._prospective({}, {}, extra=ks)

        def op() -> int:
            if len(self._slots) >= MAX_KITES:
                raise ValueError(full)
            slot = self._new_slot(ks, self._free_launch())
            slot.owner = owner
            slots = [*self._slots, slot]
            self._relaunch(slots, {i: i for i in range(len(slots) - 1)}, self._settings)
            self._publish_idle()
            return len(slots) - 1

        return int(self._submit(op))

    def remove_kite(self, kite_index: int) -> None:
        """Take kite ``kite_index`` out of the sky (the others keep flying; indices after it shift
        down by one). ValueError for the last kite."""
        with self._lock:
            sid = self._slot(kite_index).id
            if len(self._slots) == 1:
                raise ValueError(Message("world.last_kite", "the last kite cannot be removed"))

        def op() -> None:
            old = self._slots
            idx = next(i for i, sl in enumerate(old) if sl.id == sid)
            slots = [sl for sl in old if sl.id != sid]
            keep = {b: (b if b < idx else b + 1) for b in range(len(slots))}
            self._relaunch(slots, keep, self._settings)
            self._publish_idle()

        self._submit(op)

    def _free_launch(self) -> tuple[float, float]:
        """The nearest place across the wind, LAUNCH_SPACING m from every flyer."""
        a = math.radians(self._settings.wind_dir_deg)
        side = np.array([-math.sin(a), math.cos(a)])
        taken = [np.asarray(sl.launch) for sl in self._slots]
        for j in range(1, 4 * MAX_KITES):
            off = (j + 1) // 2 * (1 if j % 2 else -1) * LAUNCH_SPACING
            p = side * off
            if all(np.linalg.norm(p - q) > 0.5 * LAUNCH_SPACING for q in taken):
                return float(p[0]), float(p[1])
        return float(side[0] * 100.0), float(side[1] * 100.0)

    def owner(self, kite_index: int) -> int | None:
        with self._lock:
            return self._slot(kite_index).owner

    def own_kite(self, client_id: int) -> int | None:
        """The index of the kite browser ``client_id`` flies, or None."""
        with self._lock:
            for i, sl in enumerate(self._slots):
                if sl.owner == client_id:
                    return i
        return None

    def set_owner(self, kite_index: int, client_id: int | None) -> None:
        """Give kite ``kite_index`` to browser ``client_id`` (None frees it). A browser flies one
        kite: any other it owned becomes free."""
        with self._lock:
            slot = self._slot(kite_index)
            if client_id is not None:
                for sl in self._slots:
                    if sl.owner == client_id and sl is not slot:
                        sl.owner = None
            slot.owner = client_id
        self._refresh_snapshot()

    def take_kite(self, kite_index: int, client_id: int) -> None:
        """Browser ``client_id`` takes kite ``kite_index`` if nobody flies it (PermissionError)."""
        with self._lock:
            slot = self._slot(kite_index)
            if slot.owner not in (None, client_id):
                raise PermissionError(
                    Message(
                        "world.taken",
                        "kite {index} is flown by {who}",
                        index=kite_index,
                        who=_flyer(slot.owner),
                    )
                )
            self.set_owner(kite_index, client_id)

    def release(self, client_id: int) -> None:
        """Free every kite browser ``client_id`` flies (it has gone)."""
        with self._lock:
            for sl in self._slots:
                if sl.owner == client_id:
                    sl.owner = None
        self._refresh_snapshot()

    def register_source(self, source: InputSource, kite_index: int) -> None:
        """Bind ``source`` to kite ``kite_index``: from the next block it steers that kite and
        receives its per-step feedback. A source steers one kite; a kite has one source
        (ValueError if either is already bound)."""
        for name in ("hand_target", "reel_rate", "on_feedback"):
            if not callable(getattr(source, name, None)):
                raise TypeError(f"an input source needs a {name}() method")
        with self._lock:
            slot = self._slot(kite_index)
            if any(sl.source is source for sl in self._slots):
                raise ValueError("this source already steers a kite; unregister it first")
            if slot.source is not None:
                raise ValueError(
                    f"kite {kite_index} is already steered by its {_source_name(slot.source)}"
                )
            slot.source = source

    def steered_kite(self, source: InputSource) -> int | None:
        """The index of the kite ``source`` steers now, or None (never bound, unbound, or its
        kite was removed)."""
        with self._lock:
            return next((i for i, sl in enumerate(self._slots) if sl.source is source), None)

    def unregister_source(self, source: InputSource) -> None:
        """Unbind ``source``; its kite goes back to its hand marker (left where the hand is)."""
        with self._lock:
            for i, sl in enumerate(self._slots):
                if sl.source is source:
                    sl.marker.set(self.inputs.hand[i].copy())
                    sl.source = None

    # ------------------------------------------------------------------ thread

    def _submit(self, fn: Callable[[], Any], wait: bool = True) -> Any:
        """Run ``fn`` on the physics thread at the next block boundary (at once when the thread is
        not running) and hand back its result or exception."""
        op = _Op(fn)
        running = self._thread is not None and self._thread.is_alive()
        if not running:
            with self._lock:
                op.run()
        else:
            with self._lock:
                self._pending.ops.append(op)
            self._wake.set()
            if not wait:
                return None
            if not op.done.wait(APPLY_TIMEOUT):
                raise TimeoutError(
                    Message("world.timeout", "the physics thread did not apply the change in time")
                )
        if op.error is not None:
            raise op.error
        return op.result

    def start(self) -> None:
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="takoage-physics", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    @property
    def alive(self) -> bool:
        """Whether the physics thread runs."""
        return self._thread is not None and self._thread.is_alive()

    def run_blocks(self, n: int) -> None:
        """Advance ``n`` blocks synchronously in the caller's thread (tests, headless use; do not
        call while the thread runs). Failures recover as in the thread."""
        for _ in range(n):
            try:
                self._apply_pending()
                self._block()
            except Exception as e:
                self._recover(e)

    def _run(self) -> None:
        wall0 = time.perf_counter()
        sim_done = 0.0  # simulated seconds owed to the wall clock since wall0, at speed
        max_lag_s = 0.25
        while not self._stop.is_set():
            try:
                self._apply_pending()
                with self._lock:
                    paused = self._paused
                    steps = self._pending.steps
                    self._pending.steps = 0
                    speed = self._settings.speed
                if paused:
                    for _ in range(steps):
                        self._block()
                    self._publish_idle()
                    self._wake.wait(0.05)
                    self._wake.clear()
                    wall0, sim_done = time.perf_counter(), 0.0
                    continue
                now = time.perf_counter()
                span = self.block_span()
                owed = (now - wall0) * speed - sim_done
                if owed > max_lag_s:  # fell behind: drop the debt instead of fast-forwarding
                    sim_done += owed - span
                    owed = span
                if owed >= span:
                    self._block()
                    sim_done += span
                else:
                    self._wake.wait((span - owed) / max(speed, 1e-3))
                    self._wake.clear()
                if now - wall0 > 60.0:  # keep the float sums small
                    wall0 += now - wall0
                    sim_done = 0.0
            except Exception as e:  # the thread must never die silently
                self._recover(e)
                self._stop.wait(0.05)
                wall0, sim_done = time.perf_counter(), 0.0

    def _recover(self, e: BaseException) -> None:
        """After a failure anywhere in the loop: tell every viewer, rebuild the sky from the last
        settings that worked (a fresh wind too), keep the owners and sources."""
        self.failures += 1
        msg = f"{type(e).__name__}: {e}"
        try:
            self._on_event(
                "reset", f"The physics failed ({msg}); the sky was rebuilt from the last settings."
            )
        except Exception:
            pass
        s, kites = self._good
        owners = {sl.id: (sl.owner, sl.source) for sl in self._slots}
        for attempt in (s, Settings()):
            try:
                slots = []
                for sid, ks, launch in kites if attempt is s else [(0, KiteSettings(), (0, 0))]:
                    sl = _Slot(id=sid, settings=ks, kite=_kite_params(ks), launch=launch)
                    sl.owner, sl.source = owners.get(sid, (None, None))
                    slots.append(sl)
                self.wind = self._make_wind(attempt)
                self._relaunch(slots, {}, attempt)
                with self._lock:
                    self._pending = _Pending()
                    self._resets += 1
                self._good = self._config()
                self._publish_idle()
                return
            except Exception as e2:  # even the last good settings fail: try the defaults
                msg = f"{type(e2).__name__}: {e2}"
        try:
            self._on_event("error", f"could not rebuild the sky ({msg})")
        except Exception:
            pass

    # ------------------------------------------------------------------ inside the thread

    def _apply_pending(self) -> None:
        with self._lock:
            p = self._pending
            self._pending = _Pending(steps=p.steps)
            old = self._settings
        for op in p.ops:
            op.run()
        try:
            self._commit(p, old)
        except Exception as e:  # a refused change: the old settings stay, the viewers are told
            self._on_event("error", f"could not apply the change: {e}")
        with self._lock:
            slots = list(self._slots)
        for sid in p.tugs:
            for sl in slots:
                if sl.id == sid:
                    d = -wind.direction_vector(self._settings.wind_dir_deg)
                    sl.tug = _Tug(self.state.time, d)

    def _commit(self, p: _Pending, old: Settings) -> None:
        """Apply the queued settings ``p`` to a copy, build, and only then make them current."""
        new = dataclasses.replace(old, **p.settings) if p.settings else old
        slots = list(self._slots)
        changed_kites: dict[int, KiteSettings] = {}
        for sl in slots:
            ch = p.kites.get(sl.id)
            if ch:
                changed_kites[sl.id] = dataclasses.replace(sl.settings, **ch)
        relaunch: set[int] = set()
        if p.reset:
            relaunch = {sl.id for sl in slots}
        for sl in slots:
            ks = changed_kites.get(sl.id)
            if ks is not None and (
                ks.kite != sl.settings.kite
                or ks.tails != sl.settings.tails
                or ks.line_material != sl.settings.line_material
            ):
                relaunch.add(sl.id)
        if new.dt != old.dt or relaunch:
            # Build the new sky first: a dt or kite the physics refuses raises here, before
            # anything is committed.
            kites = [
                _kite_params(changed_kites[sl.id])
                if sl.id in relaunch and sl.id in changed_kites
                else sl.kite
                for sl in slots
            ]
            sim.check_dt(self._sim_params(kites, slots, new), new.dt)
        wind_changed = any(
            getattr(new, k) != getattr(old, k)
            for k in ("wind_model", "terrain", "grid", "gust_intensity", "seed")
        )
        if p.wind is not None and p.wind_for is not None:
            self._wind_building = False
            # The build for these settings, or for those until this change (a speed or
            # direction change below then retunes it or builds anew): dropping the latter left
            # the sky on its stand-in when the build landed with the change.
            if p.wind_for in (self._wind_key(new), self._wind_key(old)):
                self.wind = p.wind
                self._on_event("info", f"{new.wind_model} wind ready")
        if wind_changed:
            self._build_wind_async(new)
        elif new.wind_speed != old.wind_speed or new.wind_dir_deg != old.wind_dir_deg:
            # While a fluid is being built the current wind is a stand-in: retuning it would
            # leave the build for the old speed to be thrown away (its key no longer matches)
            # and the sky on the stand-in. Build for the new settings instead.
            if self._wind_building or not self.wind.retune(new.wind_speed, new.wind_dir_deg):
                self._build_wind_async(new)
        new_slots = []
        for sl in slots:
            ks = changed_kites.get(sl.id)
            if ks is None:
                new_slots.append(sl)
                continue
            if sl.id in relaunch:
                sl = dataclasses.replace(sl, settings=ks, kite=_kite_params(ks))
            else:
                sl.settings = ks
            new_slots.append(sl)
        if relaunch:
            keep = {i: i for i, sl in enumerate(new_slots) if sl.id not in relaunch}
            # Another kite is launched into the same sky: its clock runs on (a Reset restarts it).
            self._relaunch(new_slots, keep, new, keep_clock=not p.reset)
            if p.reset:
                self._resets += 1
        else:
            with self._lock:
                self._settings = self._mirror(new, new_slots)
                self._slots = new_slots
            if wind_changed or p.wind is not None or new.wind_dir_deg != old.wind_dir_deg:
                self._retarget_ground(new)
        for i, sl in enumerate(self._slots):
            self.inputs.beta_f[i] = sl.settings.beta_f
        self.kite = self._slots[0].kite
        self._good = self._config()

    def _relaunch_ids(self, ids: set[int], lengths: dict[int, float] | None = None) -> None:
        """Relaunch the kites with slot ids ``ids`` (on ``lengths[slot id]`` m of line if given);
        the others carry over and the clock runs on."""
        slots = list(self._slots)
        keep = {i: i for i, sl in enumerate(slots) if sl.id not in ids}
        self._relaunch(slots, keep, self._settings, lengths, keep_clock=True)

    def _ground(self, s: Settings) -> tuple[Any, float]:
        """The heightfield under the current wind (the fluid's own, or built for ``s``) and its
        heading (deg): the field is laid out along the wind direction."""
        hf = self.wind.terrain()
        if hf is not None:
            return hf, self.wind.heading_deg
        try:
            return self.heightfield_for(s), s.wind_dir_deg
        except Exception as e:  # a terrain that cannot be built falls back to flat ground
            self._on_event("error", f"terrain {s.terrain!r} unavailable, flying over flat: {e}")
            return None, 0.0

    def _retarget_ground(self, s: Settings) -> None:
        """Give the physics the ground of the current wind/terrain (the state carries over)."""
        hf, heading = self._ground(s)
        if hf is not self.heightfield or heading != self.params.terrain_heading_deg:
            with self._lock:
                self.heightfield, self.terrain_heading = hf, heading
                self.params = dataclasses.replace(
                    self.params, terrain=hf, terrain_heading_deg=heading
                )

    @staticmethod
    def _wind_key(s: Settings) -> Settings:
        return dataclasses.replace(
            s, kite="", tails=True, beta_f=0.0, speed=1.0, line_length=0.0, dt=0.0
        )

    def _build_wind_async(self, s: Settings) -> None:
        """Build a wind model (a fluid spin-up may take seconds) off the physics thread and hand it
        over through the pending queue; analytic winds are built at once."""
        if s.wind_model in ("uniform", "log") and s.gust_intensity == 0.0:
            with self._lock:
                self._wind_want = self._wind_key(s)  # a fluid still being built is not wanted
            self._wind_building = False
            try:
                self.wind = self._make_wind(s)
            except Exception as e:
                self._on_event("error", f"wind model refused: {e}")
            return
        key = self._wind_key(s)
        with self._lock:
            self._wind_want = key
        self._wind_building = True
        self._on_event("info", f"preparing the {s.wind_model} wind…")

        def work() -> None:
            try:
                w = self._make_wind(s)
            except Exception as e:
                with self._lock:
                    if key != self._wind_want:
                        return  # superseded: a later build decides
                    self._settings = dataclasses.replace(
                        self._settings, wind_model="uniform", gust_intensity=0.0
                    )
                self._on_event("error", f"the {s.wind_model} wind is unavailable: {e}")
                self._wind_building = False
                return
            with self._lock:
                if key != self._wind_want:
                    return  # superseded by a later build (two spin-ups of the same field end
                    # within milliseconds: this one must not replace the later one)
                self._pending.wind = w
                self._pending.wind_for = key
            self._wake.set()

        threading.Thread(target=work, name="takoage-wind-build", daemon=True).start()

    def _inputs_for_block(self, span: float) -> None:
        """Each kite's hand and reel rate for the next block, from its source."""
        st = self.state
        t_end = st.time + span
        for k, sl in enumerate(self._slots):
            src = sl.steering()
            try:
                target = src.hand_target(t_end)
                rate = src.reel_rate(t_end, float(st.line_length[k]))
            except Exception as e:  # a failing source lets go of its kite, the sky flies on
                self._on_event("error", f"kite {k}'s {_source_name(src)} failed ({e}); released")
                with self._lock:
                    sl.source = None
                    sl.marker.set(st.hand[k].copy())
                target, rate = None, None
            hand = st.hand[k].copy() if target is None else np.asarray(target, dtype=float)
            if not np.all(np.isfinite(hand)):
                hand = st.hand[k].copy()
            hand = self._reach(hand, sl.launch)
            if sl.tug is not None:
                age = t_end - sl.tug.start
                if age >= TUG_SECONDS:
                    sl.tug = None
                else:
                    hand = hand + sl.tug.direction * TUG_DISTANCE * math.sin(
                        math.pi * age / TUG_SECONDS
                    )
            self.inputs.hand[k] = hand
            if rate is None or not math.isfinite(rate):
                gap = sl.settings.line_length - float(st.line_length[k])
                rate = 0.0 if abs(gap) < 1e-6 else gap / span
            self.inputs.reel_rate[k] = max(-REEL_RATE_MAX, min(REEL_RATE_MAX, rate))

    def _block(self) -> None:
        s = self._settings
        st = self.state
        n = max(1, round(self.block_s / s.dt))
        span = n * s.dt
        self._inputs_for_block(span)
        slots = self._slots
        listeners = [(k, sl.source) for k, sl in enumerate(slots) if sl.source is not None]
        trace = sim.Trace.empty(n, len(slots)) if listeners else None
        t0 = st.time
        try:
            sim.advance(self.params, st, self.inputs, s.dt, self.wind, n, trace=trace)
            self.wind.advance(t0, span)
            for note in self.wind.notices():  # the wind tells each kind once: pass it on once
                self._on_event("info", note)
            far = np.linalg.norm(st.kite_pos - st.hand, axis=1)
            if not np.all(np.isfinite(far)) or float(far.max()) > RUNAWAY_DISTANCE:
                raise sim.SimulationDiverged(f"a kite ran away to {far.max():.3g} m from its flyer")
        except (sim.SimulationDiverged, FloatingPointError) as e:
            self._relaunch(slots, {}, s)
            self._resets += 1
            self._on_event("reset", f"The simulation went unstable and was reset ({e}).")
            trace = None
        if trace is not None:
            for k, src in listeners:
                try:
                    src.on_feedback(
                        trace.t[:n].copy(),
                        trace.hand_force[:n, k].copy(),
                        trace.tension[:n, k].copy(),
                    )
                except Exception as e:
                    self._on_event("error", f"kite {k}'s {_source_name(src)} feedback failed: {e}")
        for k, src in listeners:
            hook = getattr(src, "on_line_end", None)
            if hook is None:
                continue
            try:  # a device renders the line's first segment until the next block
                hook(
                    sim.line_end(self.params, self.state, self.inputs, k),
                    k,
                    slots[k].id,
                    s.wind_dir_deg,
                )
            except Exception as e:
                self._on_event("error", f"kite {k}'s {_source_name(src)} line model failed: {e}")
        self._outcomes()
        self._rate_window.append((time.perf_counter(), span, n))
        snap = self._make_snapshot(*self._rates())
        with self._lock:
            self._snapshot = snap

    def _flight(self, k: int, sl: _Slot) -> tuple[str, str]:
        """Kite ``k``'s flight state and cue now (physics.states.classify)."""
        st = self.state
        return states.classify(
            self.params,
            st,
            k,
            self._settings.wind_speed,
            since_launch=st.time - sl.launched_at,
            tails_removed=_tails_removed(sl),
        )

    def _outcomes(self) -> None:
        """Each kite's flight state; announce a kite coming down (crashed) or tumbling once each
        time, with its cue, and a broken spar once per launch; relaunch a tumbled kite after
        RELAUNCH_PAUSE."""
        st = self.state
        due: set[int] = set()
        for k, sl in enumerate(self._slots):
            flight, cue = self._flight(k, sl)
            sl.flight, sl.cue = flight, cue
            if flight != states.CRASHED:
                if sl.airborne_since is None:
                    sl.airborne_since = st.time
            elif sl.airborne_since is not None:
                # One message a crash: a kite bouncing or dragged along the grass comes down
                # again and again; it is news again only after REARM_SECONDS in the air.
                if st.time - sl.airborne_since >= REARM_SECONDS or "crash" not in sl.told:
                    sl.told.add("crash")
                    self._on_event("kite", f"kite {k} crashed: {cue}")
                sl.airborne_since = None
            if st.tumbled(k) and "tumble" not in sl.told:
                sl.told.add("tumble")
                sl.relaunch_at = st.time + RELAUNCH_PAUSE
                self._on_event(
                    "kite",
                    f"kite {k} tumbled at t = {st.status_time[k]:.2f} s: {cue}; relaunching in "
                    f"{RELAUNCH_PAUSE:g} s",
                )
            if st.spar_broken[k] and "spar" not in sl.told:
                sl.told.add("spar")
                self._on_event(
                    "kite", f"kite {k}: its spar broke at t = {st.spar_broke_at[k]:.2f} s"
                )
            if st.line_cut(k) and "cut" not in sl.told:
                sl.told.add("cut")
                by = int(st.cut_by[k])
                how = f"by kite {by}" if by >= 0 else "under its own pull"
                self._on_event("kite", f"kite {k}'s line was cut {how} at t = {st.cut_at[k]:.2f} s")
            if sl.relaunch_at is not None and st.time >= sl.relaunch_at:
                due.add(sl.id)
        if due:
            self._relaunch_ids(due)
            self._on_event("kite", f"relaunched {len(due)} kite(s)")

    def _publish_idle(self) -> None:
        snap = self._make_snapshot(0.0, 0.0)
        with self._lock:
            self._snapshot = snap

    def _refresh_snapshot(self) -> None:
        """A new snapshot with the current owners (the state object is not touched)."""
        with self._lock:
            old = self._snapshot
            owners = {sl.id: sl.owner for sl in self._slots}
            sources = {sl.id: _source_name(sl.steering()) for sl in self._slots}
            kites = tuple(
                dataclasses.replace(
                    kv, owner=owners.get(kv.id, kv.owner), source=sources.get(kv.id, kv.source)
                )
                for kv in old.kites
            )
            self._serial += 1
            self._snapshot = dataclasses.replace(old, kites=kites, serial=self._serial)

    def _rates(self) -> tuple[float, float]:
        w = self._rate_window
        now = time.perf_counter()
        while w and now - w[0][0] > 1.0:
            w.popleft()
        if len(w) < 2:
            return 0.0, 0.0
        elapsed = w[-1][0] - w[0][0]
        if elapsed <= 0:
            return 0.0, 0.0
        sim_s = sum(x[1] for x in list(w)[1:])
        steps = sum(x[2] for x in list(w)[1:])
        return sim_s / elapsed, steps / elapsed

    def _make_snapshot(self, rate: float, steps: float) -> Snapshot:
        st = self.state
        s = self._settings
        slots = self._slots
        rows = sim.views.Layout(self.params, st)
        chains = sim.chains(self.params, st)
        try:
            w_k = np.asarray(self.wind.sample(st.kite_pos, st.time), dtype=float)
        except Exception:
            w_k = np.zeros((len(slots), 3))
        homes = sim.hand_positions(self.params, s.wind_dir_deg)
        fb = sim.feedback(st, self.inputs)
        views = []
        for k, sl in enumerate(slots):
            flight, cue = self._flight(k, sl)
            rel = st.kite_pos[k] - st.hand[k]
            el, az = elevation_azimuth(rel, s.wind_dir_deg)
            views.append(
                KiteView(
                    index=k,
                    id=sl.id,
                    settings=sl.settings,
                    kite=sl.kite,
                    owner=sl.owner,
                    source=_source_name(sl.steering()),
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
                    string_pieces=sim.line_pieces(self.params, st, k),
                )
            )
        with self._lock:
            self._serial += 1
            serial = self._serial
            paused = self._paused
        return Snapshot(
            t=st.time,
            serial=serial,
            kites=tuple(views),
            params=self.params,
            node_pos=st.node_pos.copy(),
            chains=chains,
            physics_rate=rate,
            steps_per_s=steps,
            paused=paused,
            settings=s,
            resets=self._resets,
        )
