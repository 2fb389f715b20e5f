"""Episode sampling (Habitat's PointNav rules), determinism, dataset files and validation."""

import gzip
import json
import math

import pytest

from simhost.world.motors import sim_motor
from simhost.task.episode_sampling import (EpisodeSamplingError, RandomPairSettings, SamplerSettings, build_validation_set,
                                           easy_episode_keep_probability, sample_episodes, sample_random_pairs)
from simhost.task.episodes import FORMAT_VERSION, SCHEMA, Episode, dataset_bytes, read_dataset, write_dataset, yaw_to_quaternion
from simhost.world.geodesic import GeodesicField
from simhost.world.occupancy import is_navigable, label_components
from simhost.world.scene_model import Box, Cylinder, Scene, Texture

FLAT = Texture("solid", ((128, 128, 128),))


def two_rooms(seed: int = 1, scene_id: str | None = None) -> Scene:
    """8 m × 6 m, a partition at x = 4 m with a 1 m door, a few obstacles, a table."""
    walls = (
        Box((4.0, 1.5, 1.25), (0.05, 1.5, 1.25)),  # y 0 … 3
        Box((4.0, 5.0, 1.25), (0.05, 1.0, 1.25)),  # y 4 … 6: door at y 3 … 4
    )
    obstacles = (
        Box((2.0, 4.0, 0.4), (0.5, 0.3, 0.4), yaw=0.5),
        Cylinder((6.0, 2.0, 0.5), 0.3, 0.5),
        Box((6.0, 4.5, 0.72), (0.6, 0.4, 0.03), name="table top"),
    )
    return Scene(scene_id or f"rooms{seed}", seed, (0.0, 0.0, 8.0, 6.0), FLAT,
                 walls=walls, obstacles=obstacles)


def islands() -> Scene:
    """A 6.5 m × 5 m room with a 1.4 m square closet walled off in one corner: the closet's
    island radius is below Habitat's 1.5 m limit."""
    walls = (
        Box((1.4, 0.7, 1.25), (0.05, 0.75, 1.25)),  # x = 1.4, y 0 … 1.45
        Box((0.7, 1.4, 1.25), (0.75, 0.05, 1.25)),  # y = 1.4, x 0 … 1.45
    )
    return Scene("islands", 5, (0.0, 0.0, 6.5, 5.0), FLAT, walls=walls)


@pytest.fixture(scope="module")
def rooms_eps():
    scene = two_rooms()
    grid = sim_motor("discrete").grid(scene)
    return scene, grid, sample_episodes(scene, grid, 12, seed=4, motor="discrete")


def test_keep_probability_is_habitats_formula():
    assert easy_episode_keep_probability(1.0) == pytest.approx(0.008)
    assert easy_episode_keep_probability(1.05) == pytest.approx(0.098)
    assert easy_episode_keep_probability(1.0999) == pytest.approx(20 * 0.1199**2)
    assert easy_episode_keep_probability(1.1) == 1.0
    assert easy_episode_keep_probability(1.5) == 1.0


def test_sampled_episodes_follow_the_rules(rooms_eps):
    scene, grid, eps = rooms_eps
    comps = label_components(grid)
    assert len(eps) == 12
    assert len({e.episode_id for e in eps}) == 12
    for e in eps:
        assert is_navigable(grid, *e.start_xy) and is_navigable(grid, *e.goal_xy)
        assert comps.label_at(grid, *e.start_xy) == comps.label_at(grid, *e.goal_xy)
        assert 1.0 <= e.geodesic_length <= 30.0
        assert e.euclidean_distance == pytest.approx(math.dist(e.start_xy, e.goal_xy), abs=1e-6)
        assert e.geodesic_length == pytest.approx(
            GeodesicField(grid, e.goal_xy).distance(*e.start_xy), abs=1e-5
        )
        assert e.start_position[2] == e.goal_position[2] == 0.0
        assert -math.pi < e.start_yaw <= math.pi
        assert e.motor == "discrete" and e.scene_seed == scene.seed
        assert e.success_radius == 0.2
    ratios = [e.geodesic_length / e.euclidean_distance for e in eps]
    # Easy episodes are rare: each one below 1.1 survived a ≤ 29 % draw.
    assert sum(r < 1.1 for r in ratios) <= 4


def test_ratio_rule_rejects_easy_episodes_in_an_open_room():
    # A pillar in an open room: most pairs see each other (ratio 1, kept with probability
    # 0.008 each); with the rule off (min_ratio 1) most episodes are such straight lines.
    open_room = Scene("open", 0, (0.0, 0.0, 6.0, 6.0), FLAT,
                      obstacles=(Cylinder((3.0, 3.0, 0.5), 0.8, 0.5),))
    grid = sim_motor("discrete").grid(open_room)
    ruled = [e.geodesic_length / e.euclidean_distance
             for e in sample_episodes(open_room, grid, 8, seed=1, motor="discrete")]
    loose = [e.geodesic_length / e.euclidean_distance
             for e in sample_episodes(open_room, grid, 8, seed=1, motor="discrete",
                                      settings=SamplerSettings(min_ratio=1.0))]
    assert sum(r < 1.02 for r in ruled) <= 1
    assert sum(r < 1.02 for r in loose) >= 5


def test_min_distance_and_islands():
    scene = islands()
    grid = sim_motor("discrete").grid(scene)
    comps = label_components(grid)
    closet = comps.label_at(grid, 0.7, 0.7)
    assert comps.radii[closet] < 1.5
    eps = sample_episodes(scene, grid, 8, seed=2, motor="discrete",
                          settings=SamplerSettings(min_geodesic=3.0, min_ratio=1.0))
    for e in eps:
        assert e.geodesic_length >= 3.0
        assert comps.label_at(grid, *e.goal_xy) != closet
        assert comps.label_at(grid, *e.start_xy) != closet


def test_impossible_settings_raise():
    scene = islands()
    grid = sim_motor("discrete").grid(scene)
    with pytest.raises(EpisodeSamplingError, match=r"only 0 of 2 discrete-robot episodes after \d+ rejected draws; the rule "
                       r"that failed most \(\d+ times\): geodesic distance ≥ min_geodesic; relax it with "
                       r"--min-geodesic") as caught:
        sample_episodes(scene, grid, 2, seed=0, motor="discrete",
                        settings=SamplerSettings(min_geodesic=25.0, max_targets_per_episode=5))
    assert isinstance(caught.value, ValueError) and caught.value.rejections["too_close"] > 0


def test_random_pairs_v12_halve_the_bound_and_stay_connected():
    scene = islands()
    grid = sim_motor("velocity").grid(scene)
    comps = label_components(grid)
    eps = sample_random_pairs(scene, grid, 6, seed=3, motor="velocity")
    assert len(eps) == 6 and eps == sample_random_pairs(scene, grid, 6, seed=3, motor="velocity")
    for e in eps:  # the scene is far smaller than 10 m: the bound halved until pairs fit
        assert e.euclidean_distance < 10.0 and e.geodesic_length >= e.euclidean_distance
        assert comps.label_at(grid, *e.start_xy) == comps.label_at(grid, *e.goal_xy) != 0
    with pytest.raises(EpisodeSamplingError, match="at least min_euclidean apart"):
        sample_random_pairs(scene, grid, 1, seed=0, motor="velocity",
                            settings=RandomPairSettings(min_euclidean=80.0, floor_euclidean=40.0))
    with pytest.raises(ValueError, match="min_geodesic"):
        SamplerSettings(min_geodesic=5.0, max_geodesic=2.0)
    with pytest.raises(ValueError, match="motor: expected one of .*'tank'"):
        sample_episodes(scene, grid, 1, seed=0, motor="tank")


def test_same_seed_same_bytes(rooms_eps):
    scene, grid, eps = rooms_eps
    again = sample_episodes(scene, grid, 12, seed=4, motor="discrete")
    assert again == eps
    assert dataset_bytes(again) == dataset_bytes(eps)
    other = sample_episodes(scene, grid, 12, seed=5, motor="discrete")
    assert other != eps


def test_validation_set_spreads_over_scenes():
    scenes = [two_rooms(1), two_rooms(2, "rooms2"), islands()]

    def coarse(scene):  # 0.1 m cells keep this 100-episode build quick
        return sim_motor("velocity").grid(scene, resolution=0.1)

    eps = build_validation_set(scenes, "velocity", n_total=100, seed=0, grid_fn=coarse)
    assert len(eps) == 100
    per_scene = {s.scene_id: sum(e.scene_id == s.scene_id for e in eps) for s in scenes}
    assert per_scene == {"rooms1": 34, "rooms2": 33, "islands": 33}
    assert all(e.motor == "velocity" for e in eps)
    assert len({e.episode_id for e in eps}) == 100
    with pytest.raises(ValueError, match="unique"):
        build_validation_set([two_rooms(1), two_rooms(1)], "discrete", n_total=2)


def test_validation_set_is_deterministic_with_a_custom_grid_fn():
    calls = []

    def grid_fn(scene):
        calls.append(scene.scene_id)
        return sim_motor("discrete").grid(scene, resolution=0.1)

    a = build_validation_set([two_rooms(1)], "discrete", n_total=5, seed=3, grid_fn=grid_fn)
    b = build_validation_set([two_rooms(1)], "discrete", n_total=5, seed=3, grid_fn=grid_fn)
    assert calls == ["rooms1", "rooms1"]
    assert dataset_bytes(a) == dataset_bytes(b)


@pytest.mark.parametrize("name", ["eps.json", "eps.json.gz"])
def test_file_round_trip(tmp_path, rooms_eps, name):
    _, _, eps = rooms_eps
    path = tmp_path / name
    write_dataset(path, eps)
    assert read_dataset(path) == eps
    first = path.read_bytes()
    write_dataset(path, read_dataset(path))
    assert path.read_bytes() == first  # bit-identical on rewrite (gzip mtime fixed too)
    raw = gzip.decompress(first) if name.endswith(".gz") else first
    doc = json.loads(raw)
    assert doc["mbcx"]["schema"] == SCHEMA and doc["mbcx"]["version"] == FORMAT_VERSION
    assert "z up" in doc["mbcx"]["frame"]
    e0 = doc["episodes"][0]
    assert set(e0) == {"episode_id", "scene_id", "start_position", "start_rotation", "goals",
                       "info", "mbcx"}
    assert set(e0["goals"][0]) == {"position", "radius"}
    assert set(e0["info"]) == {"geodesic_distance", "euclidean_distance"}
    assert e0["start_rotation"] == pytest.approx(list(yaw_to_quaternion(e0["mbcx"]["start_yaw"])))


def _doc(rooms_eps):
    return json.loads(dataset_bytes(rooms_eps[2][:2]))


@pytest.mark.parametrize(
    "mutate, field",
    [
        (lambda d: d["episodes"][1].pop("scene_id"), r"episodes\[1\]\.scene_id: missing"),
        (lambda d: d["episodes"][0].update(episode_id=""), r"episodes\[0\]\.episode_id"),
        (lambda d: d["episodes"][0].update(start_position=[1, 2]), r"start_position"),
        (lambda d: d["episodes"][0]["start_position"].__setitem__(0, "x"),
         r"start_position\[0\]"),
        (lambda d: d["episodes"][0].update(start_rotation=[0, 0, 0, 1.0]), r"start_rotation"),
        (lambda d: d["episodes"][0]["goals"][0].update(radius=-0.2), r"goals\[0\]\.radius"),
        (lambda d: d["episodes"][0]["goals"].append(d["episodes"][0]["goals"][0]), r"goals"),
        (lambda d: d["episodes"][0]["goals"][0]["position"].__setitem__(2, float("nan")),
         r"goals\[0\]\.position\[2\]"),
        (lambda d: d["episodes"][0]["info"].pop("geodesic_distance"),
         r"info\.geodesic_distance: missing"),
        (lambda d: d["episodes"][0]["info"].update(euclidean_distance=99.0),
         r"euclidean_distance"),
        (lambda d: d["episodes"][0]["info"].update(geodesic_distance=0.5), r"geodesic_distance"),
        (lambda d: d["episodes"][0]["mbcx"].update(motor="tank"), r"mbcx\.motor"),
        (lambda d: d["episodes"][0]["mbcx"].update(scene_seed=1.5), r"mbcx\.scene_seed"),
        (lambda d: d["episodes"][0]["mbcx"].update(start_yaw=4.0), r"mbcx\.start_yaw"),
        (lambda d: d["episodes"][0].update(colour="red"), r"episodes\[0\]\.colour: unknown"),
        (lambda d: d["episodes"][1].update(episode_id=d["episodes"][0]["episode_id"]),
         r"episodes\[1\]\.episode_id: duplicate"),
        (lambda d: d["mbcx"].update(version=99), r"mbcx\.version"),
        (lambda d: d["mbcx"].update(schema="habitat"), r"mbcx\.schema"),
        (lambda d: d.update(episodes={}), r"bad\.json: episodes: expected a list"),  # the file, then the field
    ],
)
def test_bad_fields_are_named(tmp_path, rooms_eps, mutate, field):
    doc = _doc(rooms_eps)
    mutate(doc)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=field):
        read_dataset(path)


def test_habitat_optional_fields_are_accepted(tmp_path, rooms_eps):
    doc = _doc(rooms_eps)
    doc["episodes"][0]["shortest_paths"] = None
    doc["episodes"][0]["start_room"] = None
    path = tmp_path / "h.json"
    path.write_text(json.dumps(doc))
    assert read_dataset(path) == list(rooms_eps[2][:2])


def test_not_json_is_a_value_error(tmp_path):
    path = tmp_path / "x.json"
    path.write_text("{nope")
    with pytest.raises(ValueError, match="not a JSON"):
        read_dataset(path)


def test_episode_rotation_is_about_z():
    e = Episode("e", "s", (1.0, 1.0, 0.0), math.pi / 2, (3.0, 1.0, 0.0), 0.2, 2.5, 2.0,
                "discrete", 0)
    x, y, z, w = e.start_rotation
    assert (x, y) == (0.0, 0.0) and z == pytest.approx(math.sqrt(0.5))
    assert w == pytest.approx(math.sqrt(0.5))
    with pytest.raises(ValueError, match="start_yaw"):
        Episode("e", "s", (1.0, 1.0, 0.0), -math.pi, (3.0, 1.0, 0.0), 0.2, 2.5, 2.0,
                "discrete", 0)
