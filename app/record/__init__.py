"""The recording room: what the class measured, kept for a spreadsheet.

- ``history``: :class:`~app.record.history.KiteHistory`, every kite's flight over the last minutes
  (sampled at a fixed rate from the published world snapshots) and each browser's marked
  measurements, and the pure functions that write them as CSV.

The browser's *Data out* folder that downloads them is ``app.gui.data``.
"""

from app.record.history import KiteHistory, Mark, marks_csv, samples_csv

__all__ = ["KiteHistory", "Mark", "marks_csv", "samples_csv"]
