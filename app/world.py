"""The shared world: one simulated sky, stepped in its own thread at a fixed dt, paced to real time.

Nothing here knows about viser. The GUI, the hand marker, a gamepad or a haptic device talk to the
world only through :class:`World`'s methods, which *queue* a change; the physics thread applies
queued changes at the next step boundary, so the physics never sees a half-made change and no
callback ever runs inside a step. Readers take :meth:`World.snapshot`, an immutable copy of the
state made after each block of steps.

Time: the physics advances in blocks of ``block_s`` simulated seconds (``block_s / dt`` steps per
compiled call). The thread keeps ``simulated time = speed × wall time`` (speed 1 = real time, 0.1
= slow motion for teaching); when it falls behind by more than ``max_lag_s`` it drops the debt
rather than racing to catch up (a paused debugger or a swamped machine must not make the kite
fast-forward).

Inputs are abstract: a hand position (3,) m, world frame, and a reel rate m/s, from any source.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from physics import shapes, sim, wind

# Limits every setter clamps to (SI units). A value outside is clamped, never refused, so a GUI
# at its extremes always gives the physics something it accepts.
WIND_SPEED_RANGE = (0.0, 15.0)  # m/s
GUST_RANGE = (0.0, 1.0)  # σ/U
BETA_F_RANGE = (0.0, 2.0)
LINE_LENGTH_RANGE = (5.0, 200.0)  # m (physics.sim.LineParams limits)
SPEED_RANGE = (0.05, 2.0)  # simulated seconds per wall second
REEL_RATE_MAX = 5.0  # m/s, how fast the line follows a new target length
HAND_REACH = 25.0  # m, the hand stays within this horizontal radius of the launch point
HAND_Z_RANGE = (0.2, 4.0)  # m, a flyer's hand height above z = 0 (a stool to a raised arm)
TUG_DISTANCE = 1.0  # m, how far a quick tug moves the hand upwind
TUG_SECONDS = 0.4  # s, out and back
HISTORY_SECONDS = 30.0  # s of plotted history
HISTORY_EVERY = 0.1  # s between history samples
RUNAWAY_DISTANCE = 1.0e4  # m: a kite further than this from its flyer counts as diverged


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

    kite: preset name or .toml path. tails: fly with the preset's tails. line_length: m (target;
    the line reels toward it). wind_speed: m/s. wind_dir_deg: deg from +X toward +Y.
    gust_intensity: σ/U (0 = steady). wind_model: ``uniform``, ``log`` or ``fluid``.
    terrain: terrain name (shapes the fluid wind; drawn always). grid: fluid cells per axis.
    beta_f: force-feedback gain βF. speed: simulated s per wall s. dt: physics step, s.
    seed: gust seed.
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
class Snapshot:
    """An immutable copy of what a renderer or read-out needs, taken after a block of steps.

    t: s simulated time. serial: increases by one per block. kite: the flown KiteParams.
    params: the SimParams. kite_pos (3,) m; kite_quat (4,) (w, x, y, z) body→world; kite_vel
    (3,) m/s; node_pos (M, 3) m all chain nodes; chains: list of (kind, start, count) rows of
    node_pos (kind: physics.tether.KIND_STRING / KIND_TAIL). hand (3,) m; tension N; feedback
    (3,) N = βF·F_spring; aero_force, lift (3,) N; string_pull (3,) N the string's pull on the kite;
    alpha rad; airspeed m/s; bow m; area_ratio; line_length m (current rest length);
    elevation_deg, azimuth_deg; wind_at_kite (3,) m/s. physics_rate: simulated s per wall s over
    the last second; steps_per_s. paused; settings: the Settings in force; resets: count of
    resets so far (divergence or requested).
    """

    t: float
    serial: int
    kite: shapes.KiteParams
    params: sim.SimParams
    kite_pos: np.ndarray
    kite_quat: np.ndarray
    kite_vel: np.ndarray
    node_pos: np.ndarray
    chains: tuple[tuple[int, int, int], ...]
    hand: np.ndarray
    tension: float
    feedback: np.ndarray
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
    physics_rate: float
    steps_per_s: float
    paused: bool
    settings: Settings
    resets: int
    crashed: bool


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
        raise ValueError(f"{what} must be a finite number, got {v}")
    return min(max(v, lo_hi[0]), lo_hi[1])


@dataclass
class _Tug:
    start: float  # s simulated
    direction: np.ndarray  # (3,) unit, upwind


@dataclass
class _Pending:
    """Changes queued by callers, applied by the physics thread at the next block boundary."""

    settings: dict[str, Any] = field(default_factory=dict)
    hand: np.ndarray | None = None
    reset: bool = False
    steps: int = 0  # single-step blocks requested while paused
    tug: bool = False
    wind: wind.Wind | None = None  # a wind model built off the physics thread
    wind_for: Settings | None = None


class World:
    """One shared sky with one kite, stepped by a background thread.

    settings: the initial Settings (validated: an unknown kite raises ValueError here).
    block_s: s of simulated time per compiled call (rounded to a whole number of dt, see
        :meth:`block_span`; 8 ms = 125 blocks per simulated second by default).
    on_event: called as ``on_event(kind, message)`` from the physics thread for things every viewer
        should be told about (kind: ``"reset"``, ``"error"``, ``"info"``); keep it quick.

    Thread safety: every public method may be called from any thread.
    """

    def __init__(
        self,
        settings: Settings | None = None,
        block_s: float = 0.008,
        on_event: Callable[[str, str], None] | None = None,
    ) -> None:
        self._settings = settings or Settings()
        self.block_s = float(block_s)
        self._on_event = on_event or (lambda kind, msg: None)
        self._lock = threading.Lock()
        self._pending = _Pending()
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._paused = False
        self._thread: threading.Thread | None = None
        self._resets = 0
        self._serial = 0
        self._tug: _Tug | None = None
        self._hand_target: np.ndarray | None = None
        self._rate_window: deque[tuple[float, float, int]] = deque(maxlen=240)
        self.history: deque[tuple[float, float, float]] = deque(
            maxlen=int(HISTORY_SECONDS / HISTORY_EVERY) + 1
        )
        self._next_history = 0.0
        self._wind_building = False
        self._build(self._settings)  # raises on a bad kite, before any thread starts
        self._snapshot = self._make_snapshot(0.0, 0.0)

    # ------------------------------------------------------------------ construction

    def _kite_params(self, s: Settings) -> shapes.KiteParams:
        k = shapes.load(s.kite)
        return k if s.tails else dataclasses.replace(k, tails=())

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

    def _build(self, s: Settings, keep_wind: bool = False) -> None:
        kite = self._kite_params(s)
        if not keep_wind:
            self.wind = self._make_wind(s)
        hf, heading = self._ground(s)
        params = sim.SimParams(
            kites=(kite,),
            line=sim.LineParams(length=s.line_length),
            terrain=hf,
            terrain_heading_deg=heading,
        )
        sim.check_dt(params, s.dt)
        self.heightfield = hf
        self.kite = kite
        self.params = params
        self.state = sim.initial_state(params, s.wind_dir_deg)
        self.inputs = sim.Inputs.hold(self.state, s.beta_f)
        self._hand_target = self.state.hand[0].copy()
        self._launch_hand = self.state.hand[0].copy()
        self._line_target = s.line_length
        self._tug = None
        self.history.clear()
        self._next_history = 0.0

    # ------------------------------------------------------------------ public API (any thread)

    @property
    def settings(self) -> Settings:
        with self._lock:
            return self._settings

    def configure(self, **changes: Any) -> None:
        """Queue new settings (the names of :class:`Settings`); numbers are clamped to their
        ranges. Raises ValueError (at once, in the caller's thread) for an unknown name, a
        non-finite number, an unknown kite or wind model."""
        names = {f.name for f in dataclasses.fields(Settings)}
        clean: dict[str, Any] = {}
        for k, v in changes.items():
            if k not in names:
                raise ValueError(f"unknown setting {k!r}")
            if k == "wind_speed":
                v = _clamp(v, WIND_SPEED_RANGE, "wind speed (m/s)")
            elif k == "gust_intensity":
                v = _clamp(v, GUST_RANGE, "gust intensity")
            elif k == "beta_f":
                v = _clamp(v, BETA_F_RANGE, "βF")
            elif k == "line_length":
                v = _clamp(v, LINE_LENGTH_RANGE, "line length (m)")
            elif k == "speed":
                v = _clamp(v, SPEED_RANGE, "simulation speed")
            elif k == "wind_dir_deg":
                v = _clamp(v, (-360.0, 360.0), "wind direction (deg)")
            elif k == "wind_model" and v not in wind_models():
                raise ValueError(f"wind model {v!r} is not available here: {wind_models()}")
            elif k == "kite":
                shapes.load(v)  # validate now; the message names the problem
            elif k == "terrain" and v not in terrain_names():
                raise ValueError(f"unknown terrain {v!r}; choose one of {terrain_names()}")
            elif k == "grid" and v not in (16, 32, 64):
                raise ValueError(f"fluid grid must be 16, 32 or 64 cells, got {v!r}")
            elif k == "dt":
                v = _clamp(v, (1e-4, 5e-3), "dt (s)")
            clean[k] = v
        with self._lock:
            self._pending.settings.update(clean)
        self._wake.set()

    def set_hand(self, position: np.ndarray | tuple[float, float, float]) -> None:
        """Queue a new hand position (3,) m, world frame; clamped to the flyer's reach."""
        p = np.asarray(position, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)):
            raise ValueError(f"hand position must be finite, got {p}")
        r = math.hypot(p[0], p[1])
        if r > HAND_REACH:
            p[:2] *= HAND_REACH / r
        p[2] = min(max(p[2], HAND_Z_RANGE[0]), HAND_Z_RANGE[1])
        with self._lock:
            self._pending.hand = p
        self._wake.set()

    def reel(self, metres: float) -> None:
        """Let out (> 0) or reel in (< 0) ``metres`` of line: moves the target line length."""
        with self._lock:
            cur = self._pending.settings.get("line_length", self._settings.line_length)
        self.configure(line_length=float(cur) + float(metres))

    def tug(self) -> None:
        """A quick tug: the hand moves TUG_DISTANCE upwind and back over TUG_SECONDS."""
        with self._lock:
            self._pending.tug = True

    def reset(self) -> None:
        """Relaunch the kite with the current settings."""
        with self._lock:
            self._pending.reset = True
        self._wake.set()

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

    def hand_home(self) -> np.ndarray:
        """The launch position of the hand (3,) m."""
        return self._launch_hand.copy()

    # ------------------------------------------------------------------ thread

    def start(self) -> None:
        if self._thread is not None:
            return
        self._thread = threading.Thread(target=self._run, name="takoage-physics", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    def run_blocks(self, n: int) -> None:
        """Advance ``n`` blocks synchronously in the caller's thread (tests, headless use; do not
        call while the thread runs)."""
        for _ in range(n):
            self._apply_pending()
            self._block()

    def _run(self) -> None:
        wall0 = time.perf_counter()
        sim_done = 0.0  # simulated seconds owed to the wall clock since wall0, at speed
        max_lag_s = 0.25
        while not self._stop.is_set():
            try:
                self._apply_pending()
            except Exception as e:  # a bad change must not kill the thread
                self._on_event("error", f"could not apply the change: {e}")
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

    # ------------------------------------------------------------------ inside the thread

    def _apply_pending(self) -> None:
        with self._lock:
            p = self._pending
            self._pending = _Pending(steps=p.steps)
            old = self._settings
        new = dataclasses.replace(old, **p.settings) if p.settings else old
        rebuild = p.reset or any(
            getattr(new, k) != getattr(old, k) for k in ("kite", "tails", "dt")
        )
        wind_changed = any(
            getattr(new, k) != getattr(old, k)
            for k in ("wind_model", "terrain", "grid", "gust_intensity", "seed")
        )
        if p.wind is not None and p.wind_for is not None:
            self._wind_building = False
            if p.wind_for == self._wind_key(new):
                self.wind = p.wind
                self._on_event("info", f"{new.wind_model} wind ready")
        if wind_changed:
            self._build_wind_async(new)
        elif new.wind_speed != old.wind_speed or new.wind_dir_deg != old.wind_dir_deg:
            if not self._set_analytic(new):
                self._build_wind_async(new)
        with self._lock:
            self._settings = new
        if rebuild:
            self._build(new, keep_wind=True)
            self._resets += 1
        else:
            if wind_changed or p.wind is not None or new.wind_dir_deg != old.wind_dir_deg:
                self._retarget_ground(new)
            if new.line_length != old.line_length:
                self._line_target = new.line_length
            self.inputs.beta_f[:] = new.beta_f
        if p.hand is not None:
            self._hand_target = p.hand
        if p.tug:
            d = -wind.direction_vector(new.wind_dir_deg)
            self._tug = _Tug(self.state.time, d)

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
            self.heightfield = hf
            self.params = dataclasses.replace(self.params, terrain=hf, terrain_heading_deg=heading)

    @staticmethod
    def _wind_key(s: Settings) -> Settings:
        return dataclasses.replace(
            s, kite="", tails=True, beta_f=0.0, speed=1.0, line_length=0.0, dt=0.0
        )

    def _set_analytic(self, s: Settings) -> bool:
        """Change speed and direction of the running wind in place if it allows it."""
        return self.wind.retune(s.wind_speed, s.wind_dir_deg)

    def _build_wind_async(self, s: Settings) -> None:
        """Build a wind model (a fluid spin-up may take seconds) off the physics thread and hand it
        over through the pending queue; analytic winds are built at once."""
        if s.wind_model in ("uniform", "log") and s.gust_intensity == 0.0:
            try:
                self.wind = self._make_wind(s)
            except Exception as e:
                self._on_event("error", f"wind model refused: {e}")
            return
        key = self._wind_key(s)
        self._wind_building = True
        self._on_event("info", f"preparing the {s.wind_model} wind…")

        def work() -> None:
            try:
                w = self._make_wind(s)
            except Exception as e:
                self._on_event("error", f"the {s.wind_model} wind is unavailable: {e}")
                with self._lock:
                    self._settings = dataclasses.replace(
                        self._settings, wind_model="uniform", gust_intensity=0.0
                    )
                self._wind_building = False
                return
            with self._lock:
                self._pending.wind = w
                self._pending.wind_for = key
            self._wake.set()

        threading.Thread(target=work, name="takoage-wind-build", daemon=True).start()

    def _block(self) -> None:
        s = self._settings
        st = self.state
        n = max(1, round(self.block_s / s.dt))
        span = n * s.dt
        # Hand: the latest target plus any tug in progress.
        target = self._hand_target if self._hand_target is not None else st.hand[0]
        hand = np.array(target, dtype=float)
        if self._tug is not None:
            age = st.time + span - self._tug.start
            if age >= TUG_SECONDS:
                self._tug = None
            else:
                hand = hand + self._tug.direction * TUG_DISTANCE * math.sin(
                    math.pi * age / TUG_SECONDS
                )
        self.inputs.hand[0] = hand
        # Reel toward the target length at up to REEL_RATE_MAX.
        gap = self._line_target - float(st.line_length[0])
        self.inputs.reel_rate[0] = (
            0.0 if abs(gap) < 1e-6 else max(-REEL_RATE_MAX, min(REEL_RATE_MAX, gap / span))
        )
        t0 = st.time
        wall0 = time.perf_counter()
        try:
            sim.advance(self.params, st, self.inputs, s.dt, self.wind, n)
            self.wind.advance(t0, span)
            far = float(np.linalg.norm(st.kite_pos[0] - st.hand[0]))
            if not math.isfinite(far) or far > RUNAWAY_DISTANCE:
                raise sim.SimulationDiverged(f"kite ran away to {far:.3g} m from the flyer")
        except (sim.SimulationDiverged, FloatingPointError, ValueError) as e:
            self._build(s, keep_wind=True)
            self._resets += 1
            self._on_event("reset", f"The simulation went unstable and was reset ({e}).")
        wall = time.perf_counter() - wall0
        self._rate_window.append((time.perf_counter(), span, n))
        t = self.state.time
        if t >= self._next_history:
            self.history.append((t, float(self.state.tension[0]), float(self.state.kite_pos[0, 2])))
            self._next_history = t + HISTORY_EVERY
        del wall
        snap = self._make_snapshot(*self._rates())
        with self._lock:
            self._snapshot = snap

    def _publish_idle(self) -> None:
        snap = self._make_snapshot(0.0, 0.0)
        with self._lock:
            self._snapshot = snap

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
        pk = self.params.packed
        s = self._settings
        self._serial += 1
        rel = st.kite_pos[0] - st.hand[0]
        el, az = elevation_azimuth(rel, s.wind_dir_deg)
        try:
            w_k = self.wind.sample(st.kite_pos[:1], st.time)[0]
        except Exception:
            w_k = np.zeros(3)
        chains = tuple(
            (int(pk.c_kind[c]), int(pk.c_start[c]), int(pk.c_count[c]))
            for c in range(len(pk.c_start))
        )
        return Snapshot(
            t=st.time,
            serial=self._serial,
            kite=self.kite,
            params=self.params,
            kite_pos=st.kite_pos[0].copy(),
            kite_quat=st.kite_quat[0].copy(),
            kite_vel=st.kite_vel[0].copy(),
            node_pos=st.node_pos.copy(),
            chains=chains,
            hand=st.hand[0].copy(),
            tension=float(st.tension[0]),
            feedback=sim.feedback(st, self.inputs)[0].copy(),
            aero_force=st.aero_force[0].copy(),
            lift=st.lift[0].copy(),
            string_pull=st.chain_pull[int(pk.c_string[0])].copy(),
            alpha=float(st.alpha[0]),
            airspeed=float(st.airspeed[0]),
            bow=float(st.bow[0]),
            area_ratio=float(st.area_ratio[0]),
            line_length=float(st.line_length[0]),
            elevation_deg=el,
            azimuth_deg=az,
            wind_at_kite=np.asarray(w_k, dtype=float),
            physics_rate=rate,
            steps_per_s=steps,
            paused=self._paused,
            settings=s,
            resets=self._resets,
            crashed=bool(st.crashed[0]),
        )
