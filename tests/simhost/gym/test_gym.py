"""The Gymnasium environment (`simhost/gym`): Gymnasium's own checker passes for both robots, the
spaces, seeding, truncation and termination follow the trial's rules, and the project's Agent
driven through the environment gives the very trajectory, collisions and SPL that the same
episode gives under `simhost run` (controller and body as two processes over Zenoh)."""

from __future__ import annotations

import argparse
import dataclasses
import math
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from controller.agent import Agent, Observation
from controller.settings import AgentSettings
from protocol.transport import ZenohSettings
from simhost.cli.run import plan_for
from simhost.gym.pointnav import ACTIONS, PointNavEnv
from simhost.task.datasets import standard_dataset
from simhost.task.episodes import Episode, read_dataset, write_dataset
from simhost.task.episode_runner import run_episode
from protocol.robot_link import RobotLink, RobotLinkSettings
from simhost.world.scene_ids import load_scene
from protocol.motors import DISCRETE_MODE
from simhost.world.motors import sim_motor
from simhost.world.sim_body import SimBody
from tests.bodies import small_body
from tests.processes import controller_process, new_endpoint


@pytest.mark.parametrize("robot", ["discrete", "velocity"])
def test_check_env_passes(robot: str) -> None:
    env = gymnasium.make("simhost.gym:mbcx/PointNav-v0", motor=robot, render_mode="rgb_array", max_frames=20,
                         body=small_body(robot)).unwrapped
    assert isinstance(env, PointNavEnv)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env, skip_render_check=False)
        assert [str(w.message) for w in caught if "gymnasium" in str(w.filename)] == []
    finally:
        env.close()


def test_make_spaces_seeding_and_the_end_of_an_episode() -> None:
    env = gymnasium.make("simhost.gym:mbcx/PointNav-v0", motor="discrete", max_frames=5, body=small_body("discrete"))
    try:
        assert env.action_space == gymnasium.spaces.Discrete(4) and ACTIONS[0] == "stop"
        obs, info = env.reset(seed=3)
        first = info["episode_id"]
        assert env.observation_space.contains(obs)
        assert env.reset(seed=3)[1]["episode_id"] == first  # the same seed, the same episode
        ids = {env.reset(seed=s)[1]["episode_id"] for s in range(8)}
        assert len(ids) > 1
        # pointgoal: distance and the goal's angle from the heading, CCW positive
        obs, info = env.reset(options={"index": 0})
        (x, y, heading), (gx, gy) = info["pose"], info["goal"]
        assert obs["pointgoal_with_gps_compass"][0] == pytest.approx(math.hypot(gx - x, gy - y), rel=1e-6)
        expected = math.remainder(math.atan2(gy - y, gx - x) - heading, math.tau)
        assert obs["pointgoal_with_gps_compass"][1] == pytest.approx(expected, abs=1e-6)
        # five left turns: truncated at the frame limit, a timeout
        for n in range(5):
            obs, reward, terminated, truncated, info = env.step(2)
        assert (terminated, truncated, reward, info["outcome"], info["frames"]) == (False, True, 0.0, "timeout", 5)
        assert info["pose"][2] == pytest.approx(math.remainder(heading + math.radians(50), math.tau), abs=1e-6)
        # a stop far from the goal ends the episode as a failure (the discrete robot's rule)
        env.reset(options={"index": 0})
        obs, reward, terminated, truncated, info = env.step(0)
        assert (terminated, truncated, info["success"], info["outcome"], info["spl"]) == (True, False, False, "aborted", 0.0)
        with pytest.raises(RuntimeError, match="reset"):
            env.step(1)
        with pytest.raises(ValueError, match="episode_id"):
            env.reset(options={"episode_id": "nope"})
        with pytest.raises(ValueError, match="unknown"):
            env.reset(options={"scene": 1})
    finally:
        env.close()


def settings_mapping(settings: AgentSettings) -> dict:
    """Every field of the settings, so both sides run exactly these whatever the defaults are."""
    return {f.name: getattr(settings, f.name) for f in dataclasses.fields(settings)}


def run_by_simhost_run(robot: str, episode, frames: int, trials: int, agent: dict, tmp_path):
    """The episode as `simhost run` runs it: its plan, a SimBody, the controller process, Zenoh."""
    args = argparse.Namespace(frames=frames, trials=trials, variant=agent["variant"], agent=agent, timing="lockstep",
                              task=None)
    plan = plan_for(episode, robot, args)
    endpoint = new_endpoint()
    with SimBody(load_scene(episode.scene_id), small_body(robot)) as body, \
            controller_process(endpoint, log_path=tmp_path / f"controller_{robot}.log"), \
            RobotLink(RobotLinkSettings(zenoh=ZenohSettings(connect=(endpoint,)))) as link:
        link.wait_for_controller()
        return run_episode(link, body, plan)


def run_through_the_env(robot: str, episode, frames: int, trials: int, agent: dict, episodes=None):
    """The same episode, the project's Agent stepping through the Gymnasium environment; the trial
    calls the controller would get (start, end with outcome, path length and SPL) made here."""
    env = gymnasium.make("simhost.gym:mbcx/PointNav-v0", motor=robot, max_frames=frames, episodes=episodes,
                         body=small_body(robot))
    model = Agent(AgentSettings.from_mapping(agent))
    results = []
    try:
        for trial in range(1, trials + 1):
            obs, info = env.reset(options={"episode_id": episode.episode_id})
            if trial == 1:
                model.start_episode(info["goal"], info["stop_radius"], robot)
            model.start_trial(trial)
            path, done = [info["pose"][:2]], False
            while not done:
                x, y, heading = info["pose"]
                out = model.step(Observation(image=obs["rgb"], x=x, y=y, heading=heading,
                                             collision_hit=bool(obs["collision"][0]),
                                             collision_direction=info["collision_direction"]))
                discrete = sim_motor(robot).mode == DISCRETE_MODE
                action = ACTIONS.index(out.action) if discrete else np.array([out.linear, out.angular])
                obs, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
                if info["frames"] > len(path) - 1:  # a step was taken (a stop takes none)
                    path.append(info["pose"][:2])
            model.end_trial(success=info["success"], path_length=info["path_length"], spl=info["spl"])
            results.append((path, info))
    finally:
        env.close()
    return results


def short_episode(robot: str, episode_id: str, distance: float = 1.5, turn: float = 0.0) -> Episode:
    """A standard episode whose straight line is free (geodesic = Euclidean), its start moved to
    `distance` from the goal along that line, heading `turn` [rad] away from the goal: one that a
    trial can end in success."""
    e = next(e for e in standard_dataset(robot) if e.episode_id == episode_id)
    assert e.geodesic_length / e.euclidean_distance < 1.01
    (sx, sy), (gx, gy) = e.start_xy, e.goal_xy
    u = distance / math.hypot(sx - gx, sy - gy)
    start = (gx + u * (sx - gx), gy + u * (sy - gy), e.start_position[2])
    return dataclasses.replace(e, episode_id=f"{episode_id}-short", start_position=start,
                               start_yaw=math.remainder(math.atan2(gy - start[1], gx - start[0]) + turn, math.tau),
                               geodesic_length=distance,
                               euclidean_distance=math.dist(start, e.goal_position))


CASES = {  # robot, episode, frames per trial, trials
    "discrete, a standard episode": ("discrete", lambda: standard_dataset("discrete")[0], 120, 2),
    "discrete, short: stops at the goal": ("discrete", lambda: short_episode("discrete", "val_05-005", turn=math.radians(60)), 100, 2),
    "velocity, short: reaches the goal": ("velocity", lambda: short_episode("velocity", "val_05-001", turn=1.5), 150, 2),
}


@pytest.mark.parametrize("case", CASES)
def test_agent_through_the_env_is_identical_to_simhost_run(case: str, tmp_path) -> None:
    robot, make_episode, frames, trials = CASES[case]
    episodes = tmp_path / "episodes.json"
    write_dataset(episodes, [make_episode()])
    episode = read_dataset(episodes)[0]  # as the file holds it (rounded to 1 µm), for both sides
    agent = settings_mapping(AgentSettings(variant="full"))
    records = run_by_simhost_run(robot, episode, frames, trials, agent, tmp_path)
    results = run_through_the_env(robot, episode, frames, len(records), agent, episodes)
    assert len(results) == len(records)
    for record, (path, info) in zip(records, results):
        assert path == record.path  # the trajectory, float for float
        assert info["collisions"] == record.collisions
        assert info["spl"] == record.spl
        assert info["outcome"] == record.outcome and info["frames"] == record.frames
    if "short" in case:
        assert records[0].outcome == "success" and records[0].spl > 0.3, (records[0].outcome, records[0].reason)
    print(f"{case} ({episode.episode_id}): {len(records)} trials identical, outcomes {[r.outcome for r in records]},"
          f" frames {[r.frames for r in records]}, collisions {[r.collisions for r in records]},"
          f" SPL {[None if r.spl is None else round(r.spl, 4) for r in records]}")


def test_the_example_in_docs_gym_md_runs(capsys) -> None:
    text = (Path(__file__).resolve().parents[3] / "docs" / "gym.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    assert len([line for line in code.splitlines() if line.strip()]) <= 16
    namespace: dict = {}
    exec(compile(code, "docs/gym.md", "exec"), namespace)  # as written: 300 frames, a few seconds
    namespace["env"].close()
    out = capsys.readouterr().out
    random_line = next(line for line in out.splitlines() if line.startswith("random ("))
    model_line = next(line for line in out.splitlines() if line.startswith("MB-CX ("))
    assert "'success'" not in random_line and "'success'" in model_line, out  # what the page says it shows
    assert random_line in text and model_line in text, "the page shows the output the example prints"


def test_the_old_keyword_still_makes_the_env_and_says_it_is_deprecated() -> None:
    from simhost.gym.pointnav import PointNavEnv

    with pytest.warns(DeprecationWarning, match="motor="):
        env = PointNavEnv(robot="velocity", max_frames=2)
    assert env.motor == "velocity" and env.action_space.shape == (2,)
    env.close()


def test_with_typical_senses_the_observation_is_measured_and_info_keeps_the_truth() -> None:
    from simhost.senses.settings import named_senses

    env = PointNavEnv(motor="discrete", max_frames=40, body=small_body("discrete", senses=named_senses("typical", "discrete")))
    try:
        obs, info = env.reset(options={"index": 0})
        assert info["pose"] == pytest.approx(info["true_pose"])  # the odometry starts at the true start
        for n in range(30):
            obs, reward, terminated, truncated, info = env.step((1, 1, 2)[n % 3])
            if terminated or truncated:
                break
        (x, y, heading), (gx, gy) = info["pose"], info["goal"]
        assert obs["pointgoal_with_gps_compass"][0] == pytest.approx(math.hypot(gx - x, gy - y), rel=1e-5)  # measured
        tx, ty, _ = info["true_pose"]
        assert info["distance_to_goal"] == pytest.approx(math.hypot(gx - tx, gy - ty))  # the score's
        assert math.hypot(x - tx, y - ty) > 1e-3  # the noisy steps and the odometry parted
    finally:
        env.close()
