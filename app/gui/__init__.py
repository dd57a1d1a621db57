"""The control panels: what each browser sees and may change.

- ``classroom``: who controls the sky, browsers' names, the host code's refusals in words.
- ``guards``: no public address (viser's Share refused); the host told of codes being guessed.
- ``browser``: one browser's panel (its own widgets; a spectator's greyed out).
- ``panel``: every browser's panel for one world, the kite policy, paintings, hotkeys, cameras and
  the measurement of what each browser draws.
- ``format``: the read-outs, legends and plot axes as pure functions of a snapshot.
- ``notes``: ``notify``, a notification on one browser (a leaf every folder imports).
- ``fight``, ``designer``, ``data``: the *Fight*, *Designer* and *Data out* folders of a
  browser's panel.
- ``replay``: the class replay every screen sees and each browser's *Record and replay* folder.
"""

from app.gui.browser import BrowserPanel
from app.gui.classroom import Classroom, clean_name
from app.gui.notes import notify
from app.gui.panel import ControlPanel

__all__ = ["BrowserPanel", "Classroom", "ControlPanel", "clean_name", "notify"]
