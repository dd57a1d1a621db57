"""The one rule both recorders (history.py's samples, replay.py's frames) keep a window by."""

from __future__ import annotations

import math


def sampling(window_s: float, rate_hz: float) -> tuple[float, float, float, int]:
    """(window s, rate Hz, period s, capacity) of a recorder keeping the last ``window_s`` s at
    ``rate_hz`` per simulated second: capacity is one window at the full rate, plus one.
    ValueError names a window or rate that is not a positive number."""
    if not (math.isfinite(window_s) and window_s > 0):
        raise ValueError(f"window_s must be > 0 s, got {window_s}")
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be > 0 Hz, got {rate_hz}")
    return float(window_s), float(rate_hz), 1.0 / rate_hz, math.ceil(window_s * rate_hz) + 1
