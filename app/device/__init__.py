"""Haptic devices: the local daemon that flies a kite with a Touch/Omni, a gamepad or a simulated
device and renders its line's pull, and the server's end of their protocol.

- ``protocol``: the UDP messages (msgpack through msgspec), their checks and refusal counters.
- ``servo``: the 1 kHz force loop's law and every safety limit (pure, clock-free).
- ``link``: the daemon's UDP socket and the packet faults tests fly through.
- ``daemon``: the daemon process (``takoage device``), ``cli`` its flags.
- ``backends``: ``sim``, ``omni`` (OpenHaptics), ``gamepad`` (pygame).
- ``hub``: the server's endpoint: pairing, the device as a kite's input source, lost devices.

docs/haptics.md is the user's and the backend writer's guide.
"""
