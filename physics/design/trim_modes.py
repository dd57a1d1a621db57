"""The modes of a kite design's steady flight: the eigenvalues of the step's Jacobian about its
fixed point (physics.design.trim_linearise), each eigenvector named by what moves most in it.

The eigenvalues μ of J give λ = ln μ / dt (1/s); each eigenvector is named by what moves most in
it, in angles (rad) so that the parts compare: the kite's pitch relative to its line ("pitch"),
its roll and yaw relative to its line ("roll/yaw"), the swing of the straight line about the hand
("line pendulum"), or the line's and tails' own bending ("other").

Pure numerics: no clocks, threads or prints. Units SI. Frames and signs: docs/conventions.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from physics import kite, sim
from physics.design.trim_linearise import Linearisation

#: An eigenvalue μ within this angle (rad) of the negative real axis flips from one step to the
#: next (a frequency near the step's Nyquist frequency 1/(2 dt)): a mode of the integrator, not of
#: the kite's flight. The step's line has one that grows above ~9 m/s (its masses' velocities
#: flicker by 0.1 m/s at 10 m/s, 1.6 m/s at 15 m/s in flight); it is noted, not listed.
FLIP_ANGLE = 0.1 * math.pi
#: |μ| below this is a state the step overwrites rather than evolves (the hand's node, the
#: velocity of a node pinned to the kite): not a mode.
STRUCTURAL_MU = 1e-6
#: Modes reported per named class (pitch, roll/yaw, line pendulum), least damped first; every
#: unstable mode is reported whatever its class, and the least damped "other" mode.
MODES_PER_CLASS = 2
MODE_NAMES = ("pitch", "roll/yaw", "line pendulum", "other")
#: A mode is "other" when the line's or tails' bending is more than this many times any of the
#: kite's parts: the kite barely takes part (a line's own wave, a tail's own swing).
OTHER_FACTOR = 10.0


@dataclass(frozen=True)
class Mode:
    """One linearised mode of the steady flight (a complex pair counted once).

    name: "pitch", "roll/yaw", "line pendulum" or "other" (the line's and tails' own bending).
    eigenvalue: 1/s, λ = ln μ / dt of the step's Jacobian (the one with Im λ ≥ 0 of a pair).
    frequency_hz: |Im λ| / 2π (0 for a real mode). damping_ratio: −Re λ / |λ| (1 for a real
    decaying mode, < 0 when it grows). time_to_half_or_double_s: ln 2 / |Re λ|, the time its
    amplitude takes to halve (stable) or double (unstable). stable: Re λ < 0.
    share: the part of the eigenvector's motion (in angles) that its name stands for, 0..1.
    """

    name: str
    eigenvalue: complex
    frequency_hz: float
    damping_ratio: float
    time_to_half_or_double_s: float
    stable: bool
    share: float


def _mode_amplitudes(lin: Linearisation, v: np.ndarray) -> np.ndarray:
    """What moves in the eigenvector ``v`` (n,) complex, as angles (rad) that compare:
    (pitch, roll/yaw, line pendulum, line and tails' bending).

    The line pendulum is the swing of the hand→bridle chord, |δê| (its direction's change); the
    kite's pitch and its roll and yaw are its attitude change less that swing (a kite swinging on
    its line turns with it); the bending is the largest change of direction of any segment of
    the line (beyond the straight swing) or of a tail.
    """
    lay = lin.layout
    st = lin.state
    rot = kite.quat_to_matrix(st.kite_quat[0])
    b = np.asarray(lin.params.kites[0].bridle, dtype=float)
    hand = st.hand[0]
    chord = st.kite_pos[0] + rot @ b - hand
    length = float(np.linalg.norm(chord))
    e = chord / length
    d_att = v[6:9]
    d_bridle = v[0:3] + rot @ np.cross(d_att, b)
    d_e = (d_bridle - (d_bridle @ e) * e) / length  # complex (3,)
    swing_b = rot.T @ np.cross(e, d_e)  # the chord's rotation, body frame
    rel = d_att - swing_b
    pitch = abs(rel[0])
    roll_yaw = math.sqrt(abs(rel[1]) ** 2 + abs(rel[2]) ** 2)
    swing = float(np.linalg.norm(d_e))
    nodes = v[lay.node0 : lay.vel0].reshape(-1, 3)
    bend = 0.0
    offset = 0
    for c in sim.chains(lin.params, st):
        pos = st.node_pos[c.start : c.start + c.count]
        d = nodes[offset : offset + c.count]
        offset += c.count
        if c.kind == 0:  # the line: its bending beyond the straight swing about the hand
            d = d - (np.linalg.norm(pos - hand, axis=1) / length)[:, None] * d_bridle[None, :]
        seg = np.linalg.norm(np.diff(pos, axis=0), axis=1)
        turn = np.linalg.norm(np.diff(d, axis=0), axis=1) / np.maximum(seg, 1e-12)
        bend = max(bend, float(np.max(turn)) if len(turn) else 0.0)
    return np.array([pitch, roll_yaw, swing, bend])


def modes(lin: Linearisation, per_class: int = MODES_PER_CLASS) -> tuple[Mode, ...]:
    """The modes of the steady flight from the Jacobian's eigenvalues μ (λ = ln μ / dt).

    Each eigenvector is named by :func:`_mode_amplitudes`: the largest of the kite's pitch, roll/
    yaw and line-pendulum parts, or "other" when the line's or tails' bending is more than
    OTHER_FACTOR times all of them (the kite barely takes part). Reported: the ``per_class``
    least damped modes of each named class and every one of them that grows, and the least
    damped (or fastest growing) "other"; classes in MODE_NAMES order, least damped first. A
    complex pair is one mode (Im λ > 0); an eigenvalue that flips from step to step
    (:func:`flips`) is the integrator's and is not listed.
    """
    mu, vecs = lin.eigen
    found: list[Mode] = []
    for i in range(len(mu)):
        m = complex(mu[i])
        if abs(m) < STRUCTURAL_MU or m.imag < 0.0 or abs(np.angle(m)) > math.pi - FLIP_ANGLE:
            continue  # a state the step overwrites, the other member of a pair, or a flip
        lam = complex(np.log(m)) / lin.dt
        amp = _mode_amplitudes(lin, vecs[:, i])
        j = int(np.argmax(amp[:3]))
        if amp[3] > OTHER_FACTOR * amp[j]:
            j = 3
        total = float(amp.sum())
        rate = abs(lam.real)
        found.append(
            Mode(
                name=MODE_NAMES[j],
                eigenvalue=lam,
                frequency_hz=abs(lam.imag) / (2.0 * math.pi),
                damping_ratio=-lam.real / abs(lam) if abs(lam) > 0 else 0.0,
                time_to_half_or_double_s=math.log(2.0) / rate if rate > 0 else math.inf,
                stable=lam.real < 0.0,
                share=float(amp[j] / total) if total > 0 else 0.0,
            )
        )
    out: list[Mode] = []
    for name in MODE_NAMES:
        group = sorted((m for m in found if m.name == name), key=lambda m: -m.eigenvalue.real)
        if name == "other":
            out += group[:1]  # the line's own waves: the least damped (or fastest growing) one
        else:
            out += [m for i, m in enumerate(group) if i < per_class or not m.stable]
    return tuple(out)


def flips(lin: Linearisation) -> tuple[complex, ...]:
    """The Jacobian's eigenvalues μ that flip from step to step (within FLIP_ANGLE of the
    negative real axis) and grow (|μ| > 1): the integrator's, not the flight's; largest first."""
    mu, _ = lin.eigen
    bad = [complex(m) for m in mu if abs(np.angle(m)) > math.pi - FLIP_ANGLE and abs(m) > 1.0]
    return tuple(sorted(bad, key=lambda m: -abs(m)))


def steady_angles(lin: Linearisation) -> tuple[float, float]:
    """α (deg, the centreline's, as the step reads it at the CG) and elevation (deg, hand→CG)
    of the linearisation's fixed point."""
    st = lin.state
    u = kite.quat_to_matrix(st.kite_quat[0]).T @ np.array([lin.wind.speed, 0.0, 0.0])
    rel = st.kite_pos[0] - st.hand[0]
    return (
        math.degrees(math.atan2(u[2], -u[1])),
        math.degrees(math.atan2(rel[2], math.hypot(rel[0], rel[1]))),
    )
