"""The senses in the bodies, each tested by its effect on what the robot reports (simhost.world.sim_body,
simhost.world.kinematic, simhost.task.trial): the trial scores the truth, the frame carries the measurement."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from protocol.angles import wrap_angle
from protocol.bumpers import bumper_layout, contact_bearing
from protocol.messages import Command
from simhost.senses.actuation import ActuationSettings
from simhost.senses.bumpers import BumperSettings
from simhost.senses.camera import CameraSenseSettings
from simhost.senses.odometry import OdometrySettings
from simhost.senses.settings import SenseSettings
from simhost.task.trial import Trial, TrialSpec
from simhost.world.camera import CameraSettings
from simhost.world.designed_scenes import designed_scene
from simhost.world.engine import WorldSettings
from simhost.world.kinematic import KinematicRobot, KinematicSettings, room_with_obstacle
from simhost.world.sim_body import SimBody, SimBodySettings

SMALL = CameraSettings(width=16, height=16)


def sim_body(motor: str = "discrete", **senses) -> SimBody:
    return SimBody(designed_scene("empty_room"), SimBodySettings(motor=motor, camera=SMALL, senses=SenseSettings(**senses),
                                                                 world=WorldSettings(renderer="tiny")))


def kinematic(motor: str = "velocity", **senses) -> KinematicRobot:
    return KinematicRobot(room_with_obstacle(obstacle=None), KinematicSettings(motor=motor, senses=SenseSettings(**senses),
                                                                               camera=SMALL))


def velocity(linear: float, angular: float = 0.0, seq: int = 0) -> Command:
    return Command(seq=seq, mode="velocity", linear=linear, angular=angular)


def act(seq: int, action: str) -> Command:
    return Command(seq=seq, mode="discrete", action=action)  # type: ignore[arg-type]


def test_ideal_senses_report_the_truth_bit_for_bit() -> None:
    with sim_body() as body:
        body.reset(-1.0, 0.3, 0.4, episode="e", trial=2)
        for n in range(40):
            body.step(act(n, ("forward", "left", "forward", "right")[n % 4]))
            sensed, truth = body.sense(), body.truth()
            assert (sensed.x, sensed.y, sensed.heading, sensed.collision) == (truth.x, truth.y, truth.heading, truth.collision)
            assert np.array_equal(sensed.image, body.robot.render(16, 16, SMALL.fov_deg)) and not sensed.dropped


def test_frame_n_carries_the_render_of_frame_n_minus_k() -> None:
    k = 2
    with sim_body(camera=CameraSenseSettings(delay_frames=k)) as body:
        body.reset(-2.0, 0.0, 0.0, episode="e", trial=1)
        renders, sent = [body.robot.render(16, 16, SMALL.fov_deg)], [body.sense().image]
        for n in range(8):
            body.step(act(n, "left"))
            renders.append(body.robot.render(16, 16, SMALL.fov_deg))
            sent.append(body.sense().image)
            assert body.sense().heading == body.truth().heading  # the pose is this frame's
        for n, image in enumerate(sent):
            assert np.array_equal(image, renders[max(0, n - k)])
        assert not np.array_equal(renders[-1], renders[-1 - k])  # turning changed the view: the test can fail


def test_scale_1_05_makes_a_straight_run_read_5_percent_long() -> None:
    odometry = OdometrySettings(pose="dead_reckoning", scale=1.05)
    robot = kinematic(odometry=odometry)
    robot.reset(1.0, 3.0, 0.0)
    for n in range(60):
        robot.step(velocity(0.5, seq=n))
    true_run, reported = robot.truth().x - 1.0, robot.sense().x - 1.0
    assert true_run > 0.5 and not robot.truth().collision.hit
    assert reported / true_run == pytest.approx(1.05, abs=1e-9)


def test_the_gyros_heading_error_grows_as_its_drift_rate_times_time() -> None:
    drift = 3.0  # [deg/min]
    robot = kinematic(odometry=OdometrySettings(pose="dead_reckoning", heading="gyro", gyro_drift_deg_min=drift))
    robot.reset(3.0, 3.0, 0.0, episode="e7", trial=1)
    errors = []
    for n in range(1, 901):  # 30 s at 30 Hz, turning on the spot
        robot.step(velocity(0.0, 0.2, seq=n))
        if n % 300 == 0:
            errors.append(abs(wrap_angle(robot.sense().heading - robot.truth().heading)))
    for minutes, error in zip((1 / 6, 2 / 6, 3 / 6), errors):
        assert math.degrees(error) == pytest.approx(drift * minutes, rel=1e-6)


def test_bumper_zones_report_their_centre_and_a_rear_contact_not_at_all() -> None:
    robot = kinematic(bumpers=BumperSettings(layout="kobuki"))
    robot.reset(5.5, 3.0, math.radians(20))  # a wall ahead, hit at 20° off straight
    hits = 0
    for n in range(40):
        robot.step(velocity(1.0, seq=n))
        truth, sensed = robot.truth(), robot.sense()
        if truth.collision.hit:
            hits += 1
            zone = bumper_layout("kobuki").zone_of(contact_bearing(truth.collision.direction, truth.heading))
            assert sensed.collision.hit and sensed.collision.force == 0.0
            assert wrap_angle(sensed.collision.direction - (truth.heading + zone.centre + math.pi)) == pytest.approx(0.0, abs=1e-12)
            assert sensed.collision.direction != truth.collision.direction  # the exact push is not what goes out
    assert hits > 0
    robot.reset(0.5, 3.0, 0.0)  # a wall behind: reversing into it
    rear = 0
    for n in range(40):
        robot.step(velocity(-1.0, seq=n))
        if robot.truth().collision.hit:
            rear += 1
            assert not robot.sense().collision.hit
    assert rear > 0


def test_a_rear_contact_still_counts_in_the_score() -> None:
    robot = kinematic(bumpers=BumperSettings(layout="kobuki"))
    spec = TrialSpec(episode_id="e", trial=1, start=(0.5, 3.0, 0.0), goal=(5.0, 3.0), success_rule="centre_within",
                     max_frames=30)
    trial = Trial(robot, spec)
    frame = trial.reset()
    n = 0
    while frame is not None:
        assert not frame.collision.hit
        frame = trial.step(velocity(-1.0, seq=n))
        n += 1
    assert trial.record.collisions > 0


def test_the_drop_rate_is_within_its_binomial_interval() -> None:
    p, n = 0.3, 600
    with sim_body(camera=CameraSenseSettings(drop_probability=p)) as body:
        body.reset(-2.0, 0.0, 0.0, episode="e", trial=1)
        dropped = 0
        for i in range(n):
            body.step(act(i, ("left", "right")[i % 2]))
            dropped += body.sense().dropped
    sd = math.sqrt(n * p * (1 - p))
    assert abs(dropped - n * p) < 4 * sd  # 4σ: fails about once in 16 000 seeds; this seed is fixed


def test_sliding_off_stops_the_robot_at_the_contact() -> None:
    outcomes = {}
    for sliding in (True, False):
        with sim_body(actuation=ActuationSettings(sliding=sliding)) as body:
            body.reset(2.5, 0.0, math.radians(30), episode="e", trial=1)  # the wall at x = 2.95, met at 30° off square
            for n in range(6):
                body.step(act(n, "forward"))
            outcomes[sliding] = body.truth()
    slid, stopped = outcomes[True], outcomes[False]
    assert slid.y > stopped.y + 0.3  # with sliding the robot goes on along the wall
    assert stopped.x == pytest.approx(2.95 - 0.1, abs=0.005)  # without: it stands at the wall, its radius off
    assert stopped.collision.hit and wrap_angle(stopped.collision.direction - math.pi) == pytest.approx(0.0, abs=1e-3)  # the wall's normal
    assert slid.collision.hit and slid.x == pytest.approx(2.95 - 0.1, abs=0.005)


def test_the_locobot_noise_changes_the_executed_step_reproducibly_per_trial() -> None:
    def run(trial: int) -> list[tuple[float, float, float]]:
        with sim_body(actuation=ActuationSettings(locobot_multiplier=0.5)) as body:
            body.reset(-2.0, 0.0, 0.0, episode="e", trial=trial)
            poses = []
            for n in range(10):
                body.step(act(n, ("forward", "left")[n % 2]))
                poses.append(body.truth().pose)
            return poses
    first = run(1)
    assert run(1) == first and run(2) != first
    exact = [(-2.0 + 0.25 * ((n + 2) // 2) * 1.0, 0.0, 0.0) for n in range(10)]
    assert max(abs(a[1] - b[1]) for a, b in zip(first, exact)) > 0.01  # it drifted sideways


def test_a_command_latency_delays_the_velocity_robots_motion() -> None:
    delayed, now = kinematic(actuation=ActuationSettings(command_latency=3)), kinematic()
    for robot in (delayed, now):
        robot.reset(1.0, 3.0, 0.0)
    xs = {id(r): [] for r in (delayed, now)}
    for n in range(10):
        for robot in (delayed, now):
            robot.step(velocity(0.5, seq=n))
            xs[id(robot)].append(robot.truth().x)
    assert xs[id(delayed)][:3] == [1.0] * 3
    assert xs[id(delayed)][3:] == pytest.approx(xs[id(now)][:7])


def test_the_trial_scores_the_truth_and_records_the_odometry_beside_it() -> None:
    robot = kinematic(odometry=OdometrySettings(pose="dead_reckoning", scale=1.5))
    spec = TrialSpec(episode_id="e", trial=1, start=(1.0, 3.0, 0.0), goal=(3.0, 3.0), success_rule="centre_within",
                     success_radius=0.2, max_frames=200)
    trial = Trial(robot, spec)
    frame, n = trial.reset(), 0
    while frame is not None:
        frame = trial.step(velocity(0.5, seq=n))
        n += 1
    record = trial.record
    assert record.outcome == "success"
    assert math.hypot(record.path[-1][0] - 3.0, record.path[-1][1] - 3.0) <= 0.2  # judged where it truly is
    assert record.odometry[-1][0] - 1.0 == pytest.approx(1.5 * (record.path[-1][0] - 1.0))  # it believed itself further
    assert frame is None and len(record.odometry) == len(record.path)


def test_a_body_refuses_senses_that_are_not_senses() -> None:
    with pytest.raises(ValueError, match="senses: expected SenseSettings"):
        SimBodySettings(senses={"odometry": {}})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="actuation.sliding: applies to the other robot"):
        SimBodySettings(motor="velocity", senses=SenseSettings(actuation=ActuationSettings(sliding=False)))


def test_settings_round_trip_with_their_senses() -> None:
    settings = SimBodySettings(motor="discrete", senses=SenseSettings(camera=CameraSenseSettings(noise=0.1),
                                                                     actuation=ActuationSettings(sliding=False)))
    assert SimBodySettings.from_dict(settings.to_dict()) == settings
    legacy = {k: v for k, v in settings.to_dict().items() if k != "senses"}  # a job written before senses
    assert SimBodySettings.from_dict(legacy).senses.is_ideal
    assert settings.senses.changes() == {"camera": {"noise": 0.1}, "actuation": {"sliding": False}}
    assert dataclasses.replace(settings, senses=SenseSettings()).senses.changes() == {}


def test_the_episode_start_declares_what_the_body_senses() -> None:
    from protocol.codec import decode
    from protocol.messages import EpisodeStart
    from simhost.senses.settings import named_senses
    from simhost.task.episode_runner import EpisodePlan, run_episode
    from simhost.task.tasks import task_named
    from simhost.transport.inproc import InprocLink

    robot = KinematicRobot(room_with_obstacle(), KinematicSettings(motor="velocity", camera=SMALL,
                                                                   senses=named_senses("typical", "velocity")))
    sent: list[bytes] = []
    with InprocLink() as link:
        link.taps.append(lambda key, payload, direction, *rest: sent.append(payload) if direction == "out" else None)
        plan = EpisodePlan("k", start=(1.0, 3.0, 0.0), goal=(5.0, 3.0), motor="velocity",
                           task=dataclasses.replace(task_named("igibson"), max_frames=3), agent={"variant": "A2"}, max_trials=1)
        run_episode(link, robot, plan)
    start = decode(sent[0], (EpisodeStart,))
    assert (start.senses.pose, start.senses.heading, start.senses.bumpers, start.senses.camera_delay_frames) == \
        ("odometry", "gyro", "create3", 2)


def test_the_odometry_reads_the_step_the_motors_executed_but_not_a_slide() -> None:
    exact_wheels = OdometrySettings(pose="dead_reckoning", heading="gyro")
    noisy = ActuationSettings(locobot_multiplier=1.0)
    with sim_body(odometry=exact_wheels, actuation=noisy) as body:  # in the open: the wheels see every noisy step
        body.reset(-2.0, -1.0, 0.3, episode="e", trial=1)
        for n in range(12):
            body.step(act(n, ("forward", "left", "forward", "right")[n % 4]))
            sensed, truth = body.sense(), body.truth()
            assert not truth.collision.hit
            assert math.hypot(sensed.x - truth.x, sensed.y - truth.y) < 1e-9
        assert math.hypot(truth.x + 2.0, truth.y + 1.0) > 1.0  # it went somewhere
    with sim_body(odometry=exact_wheels) as body:  # sliding along the wall at x = 2.95: not seen
        body.reset(2.5, 0.0, math.radians(30), episode="e", trial=1)
        for n in range(6):
            body.step(act(n, "forward"))
        sensed, truth = body.sense(), body.truth()
        assert truth.y - sensed.y > 0.05
