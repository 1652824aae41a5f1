import math

import numpy as np
import pytest

from curvitrack.errors import InputError
from curvitrack.geometry import rotation_zyx
from curvitrack.sim.camera import CameraPose, FollowerCamera, PinholeCamera
from curvitrack.sim.sensor_config import CameraConfig, FollowerCameraConfig
from curvitrack.sim.trajectory import VesselTrajectory

HEIGHT = 4.0
FORWARD_EDGE = HEIGHT * math.tan(math.radians(69.0 / 2))  # wide axis along body x by default
LATERAL_EDGE = HEIGHT * math.tan(math.radians(42.0 / 2))
CAMERA = np.array([0.0, 0.0, HEIGHT])


def _trajectory(t, x, y, heading, z=None):
    zeros = np.zeros_like(t)
    z = zeros if z is None else z
    vx, vy = np.gradient(x, t), np.gradient(y, t)
    return VesselTrajectory(
        t=t,
        x=x,
        y=y,
        z=z,
        roll=zeros,
        pitch=zeros,
        heading=heading,
        vx=vx,
        vy=vy,
        vz=np.gradient(z, t),
        heading_rate=np.gradient(np.unwrap(heading), t),
        surge=np.hypot(vx, vy),
        sway=zeros,
        thrust_left=zeros,
        thrust_right=zeros,
    )


def test_point_below_visible_and_above_or_far_not():
    camera = PinholeCamera()
    assert camera.visible(CAMERA, 0.0, [0.0, 0.0, 0.0])
    assert not camera.visible(CAMERA, 0.0, [0.0, 0.0, HEIGHT + 1.0])  # behind the camera
    assert not camera.visible([0.0, 0.0, 11.0], 0.0, [0.0, 0.0, 0.0])  # beyond max_range 10 m


@pytest.mark.parametrize("yaw", [0.0, math.pi / 2, -2.0])
def test_field_of_view_edges_follow_yaw(yaw):
    camera = PinholeCamera()
    forward = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    left = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    ground = CAMERA - [0.0, 0.0, HEIGHT]
    assert camera.visible(CAMERA, yaw, ground + 0.98 * FORWARD_EDGE * forward)
    assert not camera.visible(CAMERA, yaw, ground + 1.02 * FORWARD_EDGE * forward)
    assert camera.visible(CAMERA, yaw, ground - 0.98 * LATERAL_EDGE * left)
    assert not camera.visible(CAMERA, yaw, ground - 1.02 * LATERAL_EDGE * left)
    # the narrow side is narrower: a point at the forward edge's distance but lateral is out
    assert not camera.visible(CAMERA, yaw, ground + 0.98 * FORWARD_EDGE * left)


def test_wide_axis_lateral_swaps_the_sides():
    camera = PinholeCamera(CameraConfig(wide_axis="lateral"))
    assert camera.visible(CAMERA, 0.0, [0.0, 0.98 * FORWARD_EDGE, 0.0])
    assert not camera.visible(CAMERA, 0.0, [0.98 * FORWARD_EDGE, 0.0, 0.0])


def test_rotation_matrix_matches_yaw_and_tilt_moves_the_view():
    camera = PinholeCamera()
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(-4, 4, 200), rng.uniform(-4, 4, 200), np.zeros(200)])
    yaw = 0.7
    level = camera.visible(CAMERA, yaw, points)
    assert 0 < level.sum() < len(points)
    np.testing.assert_array_equal(level, camera.visible(CAMERA, rotation_zyx(0, 0, yaw), points))
    # rolled 25 deg right (positive roll about +x, left side up): the belly and the optical
    # axis (-z body) swing to the left (+y)
    rolled = rotation_zyx(math.radians(25.0), 0.0, 0.0)
    left = [0.0, HEIGHT * math.tan(math.radians(25.0)), 0.0]
    assert camera.visible(CAMERA, rolled, left)
    assert not camera.visible(CAMERA, 0.0, left)
    assert not camera.visible(CAMERA, rolled, [0.0, -left[1], 0.0])


def test_corners_required_near_the_edge():
    centre = [0.97 * FORWARD_EDGE, 0.0, 0.0]  # tag corners stick 0.25 m past the edge
    pose = CameraPose(position=CAMERA, yaw=0.0)
    seen, distance = PinholeCamera().marker_visible(pose, centre, 0.0)
    assert seen[0] and distance[0] == pytest.approx(math.hypot(centre[0], HEIGHT))
    seen, _ = PinholeCamera(CameraConfig(require_corners=True)).marker_visible(pose, centre, 0.0)
    assert not seen[0]
    seen, _ = PinholeCamera(CameraConfig(require_corners=True)).marker_visible(pose, [0, 0, 0], 1.0)
    assert seen[0]


def test_bad_camera_inputs_raise():
    camera = PinholeCamera()
    with pytest.raises(InputError, match="camera_position"):
        camera.visible([0.0, math.nan, 4.0], 0.0, [0.0, 0.0, 0.0])
    with pytest.raises(InputError, match=r"point_world.*shape"):
        camera.visible(CAMERA, 0.0, [0.0, 0.0])
    with pytest.raises(InputError, match="rotation"):
        camera.visible(CAMERA, np.eye(2), [0.0, 0.0, 0.0])


def test_follower_stays_above_a_straight_deck_and_holds_height():
    t = np.arange(0.0, 20.0, 0.01)
    speed = 5.0
    z = 0.3 * np.sin(2 * math.pi * t / 5.0)
    track = FollowerCamera().track(_trajectory(t, speed * t, np.zeros_like(t), np.zeros_like(t), z))
    # velocity follows with a lag but a constant one needs no catching up
    np.testing.assert_allclose(track.position[:, 0], speed * t, atol=0.02)
    assert np.allclose(track.position[:, 1], 0.0)
    # vertical: above the lagged deck heave, always within its amplitude of the set height
    assert np.all(np.abs(track.position[:, 2] - HEIGHT) <= 0.3 + 1e-9)
    assert np.all(track.yaw == 0.0)


def test_follower_lags_in_a_turn_by_the_first_order_amount():
    # circle at angular rate w, steady state of the two lags (phasors): the velocity error is
    # v w tau_v / |1 + i w tau_v|, the position error that times tau_p / |1 + i w tau_p|
    t = np.arange(0.0, 40.0, 0.01)
    radius, speed = 10.0, 4.0
    w = speed / radius
    angle = w * t
    truth = _trajectory(
        t,
        radius * np.sin(angle),
        radius * (1 - np.cos(angle)),
        np.mod(angle + math.pi, 2 * math.pi) - math.pi,
    )
    config = FollowerCameraConfig()
    track = FollowerCamera(config).track(truth)
    tau_v, tau_p = config.velocity_time_constant, config.position_time_constant
    expected = (speed * w * tau_v / math.hypot(1.0, w * tau_v)) * tau_p / math.hypot(1.0, w * tau_p)
    error = np.hypot(track.position[:, 0] - truth.x, track.position[:, 1] - truth.y)[t > 30.0]
    assert np.mean(error) == pytest.approx(expected, rel=0.02)
    assert np.ptp(error) < 0.01 * expected


def _turn_visible_share(radius, speed, straight=5.0, turn=10.0):
    """Straight at ``speed`` for ``straight`` s, then a left turn of ``radius``; share seen."""
    t = np.arange(0.0, straight + turn, 0.01)
    w = speed / radius
    angle = np.clip(t - straight, 0.0, None) * w
    x = np.where(t < straight, speed * t, speed * straight + radius * np.sin(angle))
    y = np.where(t < straight, 0.0, radius * (1 - np.cos(angle)))
    truth = _trajectory(t, x, y, np.mod(angle + math.pi, 2 * math.pi) - math.pi)
    pose = FollowerCamera().track(truth)
    deck = np.column_stack([truth.x, truth.y, truth.z])
    seen, _ = PinholeCamera().marker_visible(pose, deck, truth.heading)
    return seen.mean()


def test_tight_fast_turn_takes_the_deck_out_of_view_but_a_gentle_one_does_not():
    assert _turn_visible_share(radius=40.0, speed=3.0) == 1.0
    assert _turn_visible_share(radius=3.0, speed=5.0) < 0.95
