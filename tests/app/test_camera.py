"""Camera presets and the per-browser rig, without a browser: the kite's outline corners (body
frame → world with its pose) go through a pinhole camera of viser's field of view; the painted
kite must cover a fair share of the view, face the camera, and stay in view when it moves."""

from __future__ import annotations

import dataclasses
import functools
import math
from contextlib import contextmanager
from types import SimpleNamespace

import numpy as np
import pytest

from app import camera
from app.world import Settings, Snapshot, World
from physics import shapes

KITES = shapes.preset_names()
SHOWN = [m for m in camera.PRESETS if m != camera.FREE]


@functools.cache
def snap_of(kite: str, line: float = 30.0, wind_dir: float = 0.0) -> Snapshot:
    """A launched kite (the world's first snapshot: in the air, in its flying attitude)."""
    return World(Settings(kite=kite, line_length=line, wind_dir_deg=wind_dir)).snapshot()


def moved(snap: Snapshot, delta: tuple[float, float, float] = (0, 0, 0), **kw: object) -> Snapshot:
    """``snap`` with its kite 0 moved by ``delta`` m (and other KiteView fields replaced)."""
    v = snap.kites[0]
    v = dataclasses.replace(v, pos=v.pos + np.asarray(delta, float), **kw)  # type: ignore[arg-type]
    return dataclasses.replace(snap, kites=(v, *snap.kites[1:]))


def in_view(snap: Snapshot, pos: np.ndarray, look: np.ndarray, margin: float = 0.95) -> bool:
    p = camera.project(camera.outline_world(snap.kites[0]), pos, look)
    return bool(np.all(p[:, 2] > 0) and np.abs(p[:, :2]).max() < margin)


def crashed(snap: Snapshot, face_up: bool) -> Snapshot:
    """The kite lying flat on the ground 12 m downwind of the flyer, crashed."""
    q = np.array([0.0, 1.0, 0.0, 0.0]) if face_up else np.array([1.0, 0.0, 0.0, 0.0])
    v = snap.kites[0]
    pos = np.array([v.hand[0] + 12.0, v.hand[1], 0.02])
    return moved(snap, tuple(pos - v.pos), quat=q, crashed=True)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- pose()


@pytest.mark.parametrize("wind_dir", [0.0, 90.0])
@pytest.mark.parametrize("line", [5.0, 30.0, 200.0])
@pytest.mark.parametrize("kite", KITES)
def test_default_view_shows_the_painted_kite_large(kite: str, line: float, wind_dir: float) -> None:
    snap = snap_of(kite, line, wind_dir)
    view = snap.kites[0]
    pos, look = camera.pose(camera.DEFAULT, snap)
    share = camera.coverage(view, pos, look)
    assert share >= 0.2, f"the kite covers {share:.0%} of the view height"
    assert in_view(snap, pos, look, 0.9)
    # The painted (front) face toward the camera, not edge-on.
    assert camera.face_angle_deg(view, pos) <= camera.FACE_LIMIT_DEG + 1.0
    # The camera is on the flyer's side of the kite and above the ground.
    assert np.dot(pos - view.pos, view.hand - view.pos) > 0
    assert pos[2] > camera.GROUND_CLEARANCE - 1e-6
    # The line leaving the kite toward the flyer is in view: its node as far down the line as
    # half the camera's distance.
    s = view.string[::-1]
    gone = np.cumsum(np.linalg.norm(np.diff(s, axis=0), axis=1))
    node = s[1 + int(np.searchsorted(gone, 0.5 * np.linalg.norm(pos - view.pos)))]
    p = camera.project(node, pos, look)[0]
    assert p[2] > 0 and abs(p[0]) < 1 and abs(p[1]) < 1


@pytest.mark.parametrize("mode", SHOWN)
@pytest.mark.parametrize("kite", KITES)
def test_every_preset_frames_the_painted_face(kite: str, mode: str) -> None:
    for snap in (snap_of(kite), snap_of(kite, 200.0, 90.0)):
        view = snap.kites[0]
        pos, look = camera.pose(mode, snap)
        assert camera.coverage(view, pos, look) >= 0.15, mode
        assert in_view(snap, pos, look), mode
        assert camera.face_angle_deg(view, pos) <= camera.FACE_LIMIT_DEG + 1.0, mode


@pytest.mark.parametrize("face_up", [True, False])
def test_a_crashed_kite_is_looked_down_on(face_up: bool) -> None:
    snap = crashed(snap_of("diamond"), face_up)
    view = snap.kites[0]
    pos, look = camera.pose(camera.DEFAULT, snap)
    assert camera.coverage(view, pos, look) >= 0.2
    assert in_view(snap, pos, look, 0.9)
    assert pos[2] > camera.GROUND_CLEARANCE - 1e-6
    # Face up, the painting is seen from above; face down, the back is (never the edge).
    angle = camera.face_angle_deg(view, pos)
    if face_up:
        assert angle <= camera.FACE_LIMIT_DEG + 1.0
    else:
        assert angle >= 180.0 - camera.FACE_LIMIT_DEG - 1.0


def test_portrait_window_fits_the_kite_across() -> None:
    snap = snap_of("yakko")
    pos, look = camera.pose(camera.DEFAULT, snap, aspect=0.6)
    p = camera.project(camera.outline_world(snap.kites[0]), pos, look, aspect=0.6)
    assert np.abs(p[:, :2]).max() < 0.9
    assert camera.coverage(snap.kites[0], pos, look, aspect=0.6) >= 0.2


def test_all_kites_frames_every_kite_left_of_the_panel() -> None:
    w = World(Settings(kite="rectangular"))
    w.add_kite("diamond", line_length=25.0)
    w.run_blocks(1)
    snap = w.snapshot()
    assert len(snap.kites) == 2
    pos, look = camera.pose("All kites", snap)
    for v in snap.kites:
        p = camera.project(camera.outline_world(v), pos, look)
        assert np.all(p[:, 2] > 0)
        assert -0.9 < p[:, 0].min() and p[:, 0].max() < 0.45  # viser's panel is on the right
        assert np.abs(p[:, 1]).max() < 0.85


def test_an_unknown_preset_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="Orbit"):
        camera.pose("Orbit", snap_of("rectangular"))


# ----------------------------------------------------------------------------- the rig


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def run(rig: camera.CameraRig, clock: Clock, snaps: list[Snapshot], seconds: float) -> list:
    """Frames at 30 fps for ``seconds`` over ``snaps`` (the last one repeats); each the pose
    sent or None."""
    out = []
    for i in range(round(seconds * 30)):
        clock.t += 1 / 30
        out.append(rig.update(snaps[min(i, len(snaps) - 1)]))
    return out


def pose_now(sent: list) -> tuple[np.ndarray, np.ndarray]:
    return next(p for p in reversed(sent) if p is not None)


def test_rig_frames_at_once_then_stays_still_while_the_kite_bobs() -> None:
    clock = Clock()
    rig = camera.CameraRig(clock=clock)
    snap = snap_of("rectangular")
    first = rig.update(snap)
    assert first is not None
    np.testing.assert_allclose(first[0], camera.pose(camera.DEFAULT, snap)[0])
    bob = [moved(snap, (0.0, 0.05 * math.sin(i / 5), 0.04 * math.cos(i / 7))) for i in range(90)]
    assert all(p is None for p in run(rig, clock, bob, 3.0)), "a bobbing kite moved the camera"


@pytest.mark.parametrize("mode", SHOWN)
def test_rig_keeps_a_swooping_kite_in_view_and_settles(mode: str) -> None:
    clock = Clock()
    rig = camera.CameraRig(mode, clock=clock)
    snap = snap_of("yakko")
    rig.update(snap)
    # The kite swoops 6 m across the wind and 2 m down over 1.5 s, then holds there.
    vel = np.array([0.0, 4.0, -4.0 / 3.0])
    path = [
        moved(snap, tuple(vel * min(i, 45) / 30), vel=vel if i < 45 else 0 * vel)  # type: ignore[arg-type]
        for i in range(46)
    ]
    sent = run(rig, clock, path, 6.0)
    rig_pose = camera.pose(mode, snap)
    for i, p in enumerate(sent):
        rig_pose = rig_pose if p is None else p
        assert in_view(path[min(i, 45)], *rig_pose, margin=1.0), (mode, i)
    pos, look = rig_pose
    end = path[-1]
    assert sent[-1] is None, "the rig did not settle"
    assert camera.coverage(end.kites[0], pos, look) >= 0.15
    np.testing.assert_allclose(pos, camera.pose(mode, end)[0], atol=0.05)


def test_rig_cuts_to_a_relaunched_kite() -> None:
    clock = Clock()
    rig = camera.CameraRig(clock=clock)
    snap = snap_of("rectangular", 200.0)
    rig.update(snap)
    back = snap_of("rectangular", 5.0)  # back at the launch, 200 m from where it was
    sent = run(rig, clock, [back], 1 / 30)
    assert sent[0] is not None
    np.testing.assert_allclose(sent[0][0], camera.pose(camera.DEFAULT, back)[0])


def test_rig_reframes_after_a_crash_and_a_wind_change() -> None:
    clock = Clock()
    rig = camera.CameraRig(clock=clock)
    rig.update(snap_of("diamond"))
    down = crashed(snap_of("diamond"), face_up=True)
    pos, look = pose_now(run(rig, clock, [down], 4.0))
    assert in_view(down, pos, look, 0.9) and pos[2] > 1.0
    turned = snap_of("diamond", 30.0, 90.0)  # the wind swings to +Y and the kite with it
    sent = run(rig, clock, [turned], 5.0)
    pos, look = pose_now(sent)
    assert sent[-1] is None
    assert camera.face_angle_deg(turned.kites[0], pos) <= camera.FACE_LIMIT_DEG + 1.0
    assert camera.coverage(turned.kites[0], pos, look) >= 0.2


def test_rig_leaves_a_user_orbit_alone_then_follows_at_their_angle() -> None:
    clock = Clock()
    rig = camera.CameraRig(clock=clock)
    snap = snap_of("rectangular")
    assert not rig.observe((0, 0, 5), (1, 1, 5))  # the browser's starting camera
    pos, look = rig.update(snap)  # type: ignore[misc]
    assert not rig.observe(pos, look), "an echo of the rig's own pose is not the user"
    mine = (pos + np.array([0.0, 3.0, 1.0]), look.copy())
    assert rig.observe(*mine), "an orbit the rig did not send is the user's"
    assert rig.held() and rig.following_user
    away = moved(snap, (6.0, 0.0, 3.0))  # out of the user's view
    sent = run(rig, clock, [away], camera.USER_HOLD_S - 0.5)
    assert all(p is None for p in sent), "the rig moved the camera while the user held it"
    pos2, look2 = pose_now(run(rig, clock, [away], 4.0))
    # Following, the camera keeps the user's offset from the kite (their angle and zoom).
    np.testing.assert_allclose(pos2 - mine[0], (6.0, 0.0, 3.0), atol=0.05)
    np.testing.assert_allclose(look2 - mine[1], (6.0, 0.0, 3.0), atol=0.05)
    # Picking the preset again goes back to its framing.
    rig.set_mode(camera.DEFAULT)
    pos3, _ = pose_now(run(rig, clock, [away], 4.0))
    np.testing.assert_allclose(pos3, camera.pose(camera.DEFAULT, away)[0], atol=0.05)


def test_late_echoes_of_a_glide_are_not_taken_for_the_user() -> None:
    """A loaded browser reports the poses it was sent tens of seconds late, in order; none of
    them is the user's orbit, so the rig keeps its preset (the classroom e2e test once caught a
    late echo frozen as the user's zoom, the kite at 0.8 % of the view)."""
    clock = Clock()
    rig = camera.CameraRig(clock=clock)
    snap = snap_of("rectangular")
    assert not rig.observe((0, 0, 5), (1, 1, 5))  # the browser's starting camera
    first = rig.update(snap)
    assert first is not None
    # The kite crosses the sky at 3 m/s for 5 s: the rig glides after it all the way.
    swoop = [moved(snap, (0.1 * i, 0.0, 0.0), vel=np.array([3.0, 0.0, 0.0])) for i in range(150)]
    sent = [first, *run(rig, clock, swoop, 5.0)]
    poses = [p for p in sent if p is not None]
    assert len(poses) > 120, "the rig followed the kite for over 4 s"
    clock.t += 20.0  # the browser shows them now, 20 s late
    for pos, look in poses[::3]:
        assert not rig.observe(pos, look), "a late echo of the rig's own pose"
    assert not rig.following_user and not rig.held()
    mine = (poses[-1][0] + np.array([0.0, 2.0, 1.0]), poses[-1][1])
    assert rig.observe(*mine), "an orbit the rig never sent is still the user's"


def test_free_never_moves_the_camera() -> None:
    clock = Clock()
    rig = camera.CameraRig(camera.FREE, clock=clock)
    snap = snap_of("rectangular")
    assert all(p is None for p in run(rig, clock, [snap, moved(snap, (5.0, 5.0, -5.0))], 2.0))


# ----------------------------------------------------------------------------- viser glue


class FakeCamera:
    up_direction = position = look_at = None


class FakeClient:
    def __init__(self) -> None:
        self.camera = FakeCamera()
        self.batches = 0

    @contextmanager
    def atomic(self):
        self.batches += 1
        yield


def test_apply_sets_the_pose_in_one_batch_and_never_raises() -> None:
    c = FakeClient()
    assert camera.apply(c, np.array([1.0, 2.0, 3.0]), (4, 5, 6))
    assert c.camera.position == (1.0, 2.0, 3.0) and c.camera.look_at == (4.0, 5.0, 6.0)
    assert c.camera.up_direction == (0.0, 0.0, 1.0) and c.batches == 1
    gone = SimpleNamespace()  # a browser that went away: no camera at all
    assert camera.apply(gone, (1, 2, 3), (4, 5, 6)) is False


def test_initial_camera_is_the_framed_default_view() -> None:
    ic = SimpleNamespace(up=None, position=None, look_at=None)
    snap = snap_of("rectangular")
    pos, look = camera.set_initial(SimpleNamespace(initial_camera=ic), snap)
    assert ic.position == tuple(pos) and ic.look_at == tuple(look) and ic.up == (0.0, 0.0, 1.0)
    assert camera.coverage(snap.kites[0], pos, look) >= 0.2


def test_projection_matches_the_field_of_view() -> None:
    # A point at the top edge of a 75° view: 37.5° above the view direction.
    p = camera.project([10.0, 0.0, 10.0 * math.tan(math.radians(37.5))], (0, 0, 0), (1, 0, 0))
    assert p[0, 1] == pytest.approx(1.0) and p[0, 0] == pytest.approx(0.0)


@pytest.mark.parametrize("kite", ["diamond", "yakko", "edo"])
@pytest.mark.parametrize("face_up", [True, False])
def test_side_view_sees_a_grounded_kite_from_the_side(kite: str, face_up: bool) -> None:
    snap = crashed(snap_of(kite), face_up)
    view = snap.kites[0]
    pos, look = camera.pose("Side view", snap)
    assert camera.coverage(view, pos, look) >= 0.15 and in_view(snap, pos, look)
    assert pos[2] > camera.GROUND_CLEARANCE - 1e-6
    # Low and across the wind, as for a kite in the air; not looking down on it (50° and more
    # before: a view of the grass).
    d = pos - camera.kite_centre(view)
    elevation = math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
    assert elevation < 45.0, elevation
    across = abs(np.dot(d[:2] / np.linalg.norm(d[:2]), camera.wind_dir(snap)[:2]))
    assert across < math.sin(math.radians(20.0)), across  # within 20° of square to the wind
    f = look - pos
    assert math.degrees(math.atan2(-f[2], math.hypot(f[0], f[1]))) < 45.0  # the camera's pitch


def test_side_view_of_a_kite_the_physics_put_down() -> None:
    world = World(Settings(kite="diamond", wind_speed=1.0))  # too little wind: it comes down
    for _ in range(200):  # at most 40 s
        world.run_blocks(25)
        if world.snapshot().kites[0].crashed:
            break
    snap = world.snapshot()
    assert snap.kites[0].crashed
    pos, _ = camera.pose("Side view", snap)
    d = pos - camera.kite_centre(snap.kites[0])
    assert math.degrees(math.atan2(d[2], math.hypot(d[0], d[1]))) < 35.0
    # Overview still looks down on it from the flyer's side (test_a_crashed_kite_is_looked_down_on).
    over, _ = camera.pose(camera.DEFAULT, snap)
    assert over[2] > pos[2]
