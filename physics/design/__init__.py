"""Kite design exploration: measure a kite design before (and without) flying it by hand.

- :mod:`physics.design.trim`: the static trim in KiteModeler's manner from the strip model (trim
  α, its static stability, lift, drag, weight, line angle, tension, elevation, height) and the
  linearised modes of the full step about the steady flight (pitch, roll/yaw, line pendulum);
  its parts are :mod:`~physics.design.trim_statics` (the static trim and the line at rest),
  :mod:`~physics.design.trim_linearise` (the step's fixed point and Jacobian) and
  :mod:`~physics.design.trim_modes` (the modes), whose names ``trim`` also gives.
- :mod:`physics.design.evaluate`: seeded gusty flights of a design and the metrics a kite maker
  judges it by.

Pure numerics like the rest of :mod:`physics`: numbers in, numbers out. Every figure is defined
in ``docs/design.md``.
"""
