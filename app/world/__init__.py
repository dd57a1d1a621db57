"""The shared world: one simulated sky with any number of kites, stepped in its own thread at a
fixed dt, paced to real time; nothing here knows about viser.

Data flows one way. Callers (the GUI, the hand markers, a script, a device daemon) change the sky
only through :class:`World`'s methods, which queue the change for the physics thread's next block
boundary. Input sources are called by the physics thread and handed what they read (they never
call back into the World during a block). Readers (the scene, the panels, a recording) read only
:meth:`World.snapshot`, an immutable copy made after each block that carries what they draw: the
kites, the ground the physics flies over and the wind it flies in.

Modules, each the layer or the data it is named for:

- :mod:`app.world.settings`: :class:`Settings`, :class:`KiteSettings`, the limits every change is
  clamped to, and the check of a caller's changes.
- :mod:`app.world.sources`: :class:`InputSource`, :class:`HandMarker`, :class:`ScriptedSource`.
- :mod:`app.world.slots`: a kite's slot in the sky, and the queue of pending changes.
- :mod:`app.world.snapshot`: :class:`Snapshot` and :class:`KiteView`, and how one is taken.
- :mod:`app.world.core`: every field of the World with its role, and publishing snapshots.
- :mod:`app.world.wind_builder`: the wind and the ground, and building a wind off the thread.
- :mod:`app.world.sky`: the kites as SimParams, (re)launches, applying queued changes.
- :mod:`app.world.runner`: the physics thread, its blocks, the sources' inputs, the outcomes.
- :mod:`app.world.world`: :class:`World`, the public API.
"""

from app.world.runner import (
    APPLY_TIMEOUT,
    REARM_SECONDS,
    RELAUNCH_PAUSE,
    RUNAWAY_DISTANCE,
    TUG_DISTANCE,
    TUG_SECONDS,
)
from app.world.settings import (
    BETA_F_RANGE,
    DT_MIN,
    GUST_RANGE,
    HAND_REACH,
    HAND_Z_RANGE,
    KITE_FIELDS,
    LINE_LENGTH_RANGE,
    REEL_RATE_MAX,
    SPEED_RANGE,
    WIND_SPEED_RANGE,
    KiteSettings,
    Settings,
    gusts_available,
    terrain_names,
    wind_models,
)
from app.world.settings import flyer as _flyer
from app.world.slots import LAUNCH_SPACING, MAX_KITES
from app.world.snapshot import KiteView, Snapshot, elevation_azimuth
from app.world.sources import HandMarker, InputSource, ScriptedSource
from app.world.world import World
from physics import sim  # tests replace sim.advance through app.world.sim

__all__ = [
    "APPLY_TIMEOUT",
    "BETA_F_RANGE",
    "DT_MIN",
    "GUST_RANGE",
    "HAND_REACH",
    "HAND_Z_RANGE",
    "KITE_FIELDS",
    "LAUNCH_SPACING",
    "LINE_LENGTH_RANGE",
    "MAX_KITES",
    "REARM_SECONDS",
    "REEL_RATE_MAX",
    "RELAUNCH_PAUSE",
    "RUNAWAY_DISTANCE",
    "SPEED_RANGE",
    "TUG_DISTANCE",
    "TUG_SECONDS",
    "WIND_SPEED_RANGE",
    "HandMarker",
    "InputSource",
    "KiteSettings",
    "KiteView",
    "ScriptedSource",
    "Settings",
    "Snapshot",
    "World",
    "_flyer",
    "elevation_azimuth",
    "gusts_available",
    "sim",
    "terrain_names",
    "wind_models",
]
