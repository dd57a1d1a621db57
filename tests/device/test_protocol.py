"""The wire format: every message round-trips, every bad packet is refused with its reason."""

from __future__ import annotations

import math

import msgspec
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from msgspec.structs import replace

from app.device import protocol

STATE = protocol.State(
    v=1,
    session=7,
    seq=3,
    t=12.5,
    pos=(1.0, -2.0, 3.5),
    vel=(0.0, 10.0, 0.0),
    buttons=protocol.REEL_IN,
    reel=0.0,
    force=(0.1, 0.2, -0.3),
    flags=protocol.CLAMPED | protocol.SLEW,
    error="",
    echo_t=99.0,
    servo_hz=1000.0,
)
CMD = protocol.Cmd(
    v=1,
    session=7,
    seq=4,
    t=100.0,
    echo_seq=3,
    echo_t=12.5,
    ttl=0.04,
    anchor=(0.0, 5.0, -30.0),
    ref=(1.0, -2.0, 3.5),
    ref_vel=(0.0, 0.0, 0.0),
    stiffness=0.4,
    rest=20.0,
    damping=0.001,
    beta_f=1.0,
    force_cap=2.0,
    slew=40.0,
    enabled=True,
)
HELLO = protocol.Hello(
    v=1,
    seq=1,
    t=0.0,
    backend="sim",
    model="takoage simulated Touch",
    max_force=3.3,
    continuous_force=0.88,
    max_stiffness=0.5,
    max_damping=0.002,
    workspace_min=(-80.0, -60.0, -35.0),
    workspace_max=(80.0, 60.0, 35.0),
    servo_hz=1000.0,
)
GOOD = [
    STATE,
    CMD,
    HELLO,
    protocol.Welcome(1, 2, 0.0, 7, 0, 0.04, 500.0, "hi"),
    protocol.Refuse(1, 3, 0.0, "no"),
    protocol.Bye(1, 7, 4, 0.0, "bye"),
]


@pytest.mark.parametrize("m", GOOD, ids=lambda m: type(m).__name__)
def test_every_message_round_trips_and_is_compact(m: protocol.Message) -> None:
    data = protocol.encode(m)
    assert protocol.decode(data) == m
    assert len(data) < 200  # well within one datagram, and MAX_PACKET


def _raw(m: protocol.Message) -> list:
    """The message as the plain msgpack array it is on the wire."""
    return msgspec.msgpack.decode(protocol.encode(m))


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"", "malformed"),
        (b"\xc1", "malformed"),
        (msgspec.msgpack.encode({"type": "state"}), "malformed"),
        (msgspec.msgpack.encode(["state"]), "malformed"),
        (msgspec.msgpack.encode(["nonsense", 1, 2]), "malformed"),
        (msgspec.msgpack.encode(["state", 2, *_raw(STATE)[2:]]), "version"),
        (msgspec.msgpack.encode(["cmd", 0, *_raw(CMD)[2:]]), "version"),
        (b"\x00" * (protocol.MAX_PACKET + 1), "oversized"),
    ],
)
def test_bad_packets_are_refused_with_their_reason(data: bytes, reason: str) -> None:
    with pytest.raises(protocol.Refused) as e:
        protocol.decode(data)
    assert e.value.reason == reason


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("field", ["t", "pos", "vel", "force", "reel", "echo_t"])
def test_non_finite_numbers_are_refused(field: str, bad: float) -> None:
    value = getattr(STATE, field)
    value = (bad, 0.0, 0.0) if isinstance(value, tuple) else bad
    data = protocol.encode(replace(STATE, **{field: value}))
    with pytest.raises(protocol.Refused) as e:
        protocol.decode(data)
    assert e.value.reason == "non-finite"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("stiffness", -1.0),
        ("ttl", 0.0),
        ("ttl", 5.0),
        ("force_cap", 1e6),
        ("beta_f", -0.1),
        ("anchor", (1e9, 0.0, 0.0)),
        ("seq", -3),
    ],
)
def test_implausible_commands_are_refused(field: str, value: object) -> None:
    data = protocol.encode(replace(CMD, **{field: value}))
    with pytest.raises(protocol.Refused) as e:
        protocol.decode(data)
    assert e.value.reason == "range"


def test_a_hello_with_an_inverted_workspace_is_refused() -> None:
    data = protocol.encode(replace(HELLO, workspace_min=(80.0, -60.0, -35.0)))
    with pytest.raises(protocol.Refused, match="workspace"):
        protocol.decode(data)


def _mutations(draw: st.DrawFn) -> bytes:
    """A packet as an attacker or a broken backend might send: a good message with one field
    replaced by anything, truncated, padded, re-versioned, or plain random bytes."""
    base = list(_raw(draw(st.sampled_from(GOOD))))
    kind = draw(st.integers(0, 5))
    junk = st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-(2**63), 2**64 - 1),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=80),
        st.binary(max_size=80),
        st.lists(st.floats(allow_nan=True), max_size=5),
        st.dictionaries(st.text(max_size=3), st.integers(-(2**63), 2**63), max_size=3),
    )
    if kind == 0:
        i = draw(st.integers(0, len(base) - 1))
        base[i] = draw(junk)
    elif kind == 1:
        base = base[: draw(st.integers(0, len(base) - 1))]
    elif kind == 2:
        base = base + draw(st.lists(junk, min_size=1, max_size=4))
    elif kind == 3:
        base[1] = draw(st.integers(-5, 50).filter(lambda v: v != protocol.VERSION))
    elif kind == 4:
        return draw(st.binary(max_size=protocol.MAX_PACKET + 64))
    else:
        base.append("x" * draw(st.integers(400, 700)))
    return msgspec.msgpack.encode(base)


@settings(max_examples=1500, deadline=None)
@given(st.composite(_mutations)())
def test_any_packet_decodes_or_is_refused_never_anything_else(data: bytes) -> None:
    try:
        m = protocol.decode(data)
    except protocol.Refused as e:
        assert e.reason in protocol.REASONS
        return
    # What decodes is a checked message: every number in it is finite.
    for name in m.__struct_fields__:
        v = getattr(m, name)
        for x in v if isinstance(v, tuple) else (v,):
            assert not isinstance(x, float) or math.isfinite(x)
