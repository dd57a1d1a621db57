"""The recording room: what the class measured and saw, kept for a spreadsheet and a replay.

- ``history``: :class:`~app.record.history.KiteHistory`, every kite's flight over the last minutes
  (sampled at a fixed rate from the published world snapshots) and each browser's marked
  measurements, and the pure functions that write them as CSV.
- ``replay``: :class:`~app.record.replay.Recorder`, the sky's last 2 minutes frame by frame
  (what the scene needs to draw it again), and the replay's clock
  (:class:`~app.record.replay.Timeline`).
- ``html``: a replay as one HTML file that plays offline (viser's client, the recording inlined).

The browser's *Data out* folder that downloads the history is ``app.gui.data``; the *Record and
replay* folder and the class replay every screen sees are ``app.gui.replay``.
"""

from app.record.history import KiteHistory, Mark, marks_csv, samples_csv

__all__ = ["KiteHistory", "Mark", "marks_csv", "samples_csv"]
