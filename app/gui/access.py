"""Without a mouse, without sight: the keyboard's keys, a spoken (aria-live) description of the
kite and a tone that follows the line's pull.

- :func:`add_keys`: hotkeys for every browser (viser commands; shown in its command palette):
  the arrow keys move the hand (←/→ across the wind, ↑ walk back, ↓ walk forward), T tugs,
  I / O reel, Space pauses (the host), R resets (the host).
- :class:`Narrator`: per browser, the kite's state in a sentence for a screen reader (an
  ``aria-live`` region the page script adds), in the browser's language, when the state changes
  and every NARRATE_EVERY s, never every frame.
- the tone: a WebAudio oscillator in the page whose pitch follows the line's tension
  (:func:`tone_hz`), for pupils who cannot see the plot; each browser turns it on in *Overlays*.
"""

from __future__ import annotations

import json
import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from app.i18n import Words

if TYPE_CHECKING:
    from app.gui.browser import BrowserPanel
    from app.gui.panel import ControlPanel

HAND_STEP = 0.5
"""m the hand moves per arrow key press."""
NARRATE_EVERY = 5.0
"""s between descriptions while nothing changes (a new flight state is said at once)."""
TONE_EVERY = 0.2
"""s between pitch updates of the tone."""

#: Run once in each page (app.gui.panel adds it to PAGE_SCRIPT): the live region and the tone.
PAGE_PART = """
  var live = document.createElement("div");
  live.id = "takoage-live";
  live.setAttribute("aria-live", "polite");
  live.setAttribute("role", "status");
  live.style.cssText = "position:absolute;left:-10000px;width:1px;height:1px;overflow:hidden";
  document.body.appendChild(live);
  window.__takoageSay = function (text) { live.textContent = text; };
  var audio = null, osc = null, gain = null;
  window.__takoageTone = function (hz) {
    try {
      if (!hz) { if (gain) gain.gain.setTargetAtTime(0, audio.currentTime, 0.05); return; }
      if (!audio) {
        audio = new (window.AudioContext || window.webkitAudioContext)();
        osc = audio.createOscillator(); gain = audio.createGain();
        osc.type = "sine"; gain.gain.value = 0; osc.connect(gain); gain.connect(audio.destination);
        osc.start();
      }
      if (audio.state === "suspended") audio.resume();
      osc.frequency.setTargetAtTime(hz, audio.currentTime, 0.08);
      gain.gain.setTargetAtTime(0.08, audio.currentTime, 0.05);
    } catch (e) {}
  };
"""


def tone_hz(tension: float) -> float:
    """The tone's pitch (Hz) for a line tension (N): 220 Hz slack, 540 Hz at 5 N, 1 560 Hz at
    50 N (the square root: a doubling of the pull is about a fifth higher; clamped 0..100 N)."""
    t = min(max(float(tension), 0.0), 100.0)
    return 220.0 * math.sqrt(1.0 + t)


def describe(view: Any, t: Words) -> str:
    """One sentence on kite ``view`` (app.world.KiteView) for a screen reader, in ``t``'s words:
    its height (m), the line's pull (N) and how it flies."""
    state = str(getattr(view, "flight", "flying") or "flying")
    key = f"panel.live.state.{state}"
    words = t(key) if t.has(key) else state
    return t(
        "panel.live.describe",
        index=view.index,
        height=max(float(view.pos[2]), 0.0),
        tension=float(view.tension),
        state=words,
    )


class Narrator:
    """What one browser is told without looking: the description (on change, every few s) and,
    if it asked for it, the tone."""

    def __init__(self, panel: BrowserPanel) -> None:
        self.panel = panel
        self._said = ""
        self._state = ""
        self._at = -math.inf
        self._tone_at = -math.inf
        self.tone = False

    def frame(self, view: Any, now: float | None = None) -> None:
        """After a scene frame showing ``view`` (this browser's kite)."""
        now = time.monotonic() if now is None else now
        state = str(getattr(view, "flight", ""))
        if state != self._state or now - self._at >= NARRATE_EVERY:
            text = describe(view, self.panel.t)
            if text != self._said or state != self._state:
                self.panel.run_js(
                    f"window.__takoageSay && window.__takoageSay({json.dumps(text)});"
                )
                self._said = text
            self._state = state
            self._at = now
        if self.tone and now - self._tone_at >= TONE_EVERY:
            hz = tone_hz(float(view.tension))
            self.panel.run_js(f"window.__takoageTone && window.__takoageTone({hz:.1f});")
            self._tone_at = now

    def set_tone(self, on: bool) -> None:
        self.tone = bool(on)
        if not self.tone:
            self.panel.run_js("window.__takoageTone && window.__takoageTone(0);")


def _move_hand(control: ControlPanel, cid: int | None, across: float, back: float) -> None:
    """Move browser ``cid``'s hand ``across`` m (+ to the flyer's left) and ``back`` m upwind."""
    world = control.world
    index = 0 if cid is None else world.own_kite(cid)
    if index is None:
        raise ValueError(control.words(cid)("panel.notes.no_kite_body"))
    snap = world.snapshot()
    view = snap.kites[index]
    a = math.radians(snap.settings.wind_dir_deg)
    down = np.array([math.cos(a), math.sin(a), 0.0])  # downwind
    side = np.array([-math.sin(a), math.cos(a), 0.0])
    world.set_hand(view.hand + across * side - back * down, index, by=cid)


def add_keys(control: ControlPanel, t: Words) -> None:
    """The arrow keys and Space as commands of ``control``'s server (labels in ``t``'s words);
    T, I, O and R are added by the panel itself."""
    gui = control.server.gui
    for key, label, across, back in (
        ("arrowleft", "hand_left", HAND_STEP, 0.0),
        ("arrowright", "hand_right", -HAND_STEP, 0.0),
        ("arrowup", "walk_back", 0.0, HAND_STEP),
        ("arrowdown", "walk_forward", 0.0, -HAND_STEP),
    ):
        cmd = gui.add_command(t(f"panel.commands.{label}"), hotkey=key)  # type: ignore[arg-type]
        cmd.on_trigger(
            control._steer(lambda i, by, a=across, b=back: _move_hand(control, by, a, b))
        )
    cmd = gui.add_command(t("panel.commands.pause"), hotkey="space")  # type: ignore[arg-type]
    cmd.on_trigger(control._host(lambda: control.world.pause(not control.world.paused)))
