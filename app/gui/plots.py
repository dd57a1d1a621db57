"""What a browser's Plots folder shows: its own kite's line tension and altitude over the last
:data:`SECONDS` s, from the recorder every browser's Data out folder reads
(:class:`app.record.history.KiteHistory`, ``ControlPanel.history``).

The kite is the one the browser's read-out shows (its own, else kite 0). The recorder keeps
every kite by its slot id and its clock runs on across a sky reset, so a kite that crashed, was
relaunched or changed type keeps its curve, and the time axis always spans the last
:data:`SECONDS` s before now (never uPlot's own range around the few samples after a restart).
Pure functions of the recorder and a snapshot: no viser.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from app.record import history as rec

SECONDS = 30.0
"""s of flight the plots show, ending now."""
_TENSION = rec.FIRST + [q.key for q in rec.QUANTITIES].index("tension")
_HEIGHT = rec.FIRST + [q.key for q in rec.QUANTITIES].index("height")


def shown_index(world: Any, cid: int | None, snap: Any) -> int:
    """The index of the kite browser ``cid``'s read-out shows: its own, else kite 0."""
    index = None if cid is None else world.own_kite(cid)
    return index if index is not None and index < len(snap.kites) else 0


def series(
    recorder: rec.KiteHistory, kite_id: int, seconds: float = SECONDS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t s before now, −seconds..0; tension N; altitude m) of kite ``kite_id`` (a slot id,
    KiteView.id) over the last ``seconds`` s of the recorder's clock. With fewer than two samples
    (a kite just launched) the two ends of the axis with no values (NaN), so the axis still
    spans the whole window."""
    rows = recorder.samples(kite_id, seconds=seconds)
    if len(rows) < 2:
        nan = np.full(2, np.nan)
        return np.array([-float(seconds), 0.0]), nan, nan.copy()
    t = rows[:, rec.TIME] - recorder.clock
    return t, rows[:, _TENSION].copy(), rows[:, _HEIGHT].copy()


__all__ = ["SECONDS", "series", "shown_index"]
