"""fist.make_env: every task's environment with Gymnasium's reset/step convention."""
import importlib
import json
import os

import numpy as np
import pytest

import fist


def test_every_task_is_listed():
    assert {"pointmaze", "antmaze", "kitchen"} <= set(fist.tasks())
    assert "left" in fist.variants("pointmaze")


def test_reset_gives_the_start_fist_evaluate_draws_for_the_seed(tmp_path, pointmaze, run_fist):
    run_fist("evaluate", "pointmaze", "--oracle", "--demos", pointmaze["demos"], "--starts", 1, "--runs", 1,
             "--seed", 7, "--max-steps", 5, "--out", tmp_path, "--quiet")
    start = json.loads((tmp_path / "eval.json").read_text())["start_states"][0]
    env = fist.make_env("pointmaze", "left")
    obs, info = env.reset(seed=7)
    assert info["start"].tolist() == start
    assert obs.dtype == np.float64 and obs.shape == (4,)
    assert obs[:2].tolist() == start[:2]


def test_an_episode_stepped_from_python_equals_the_one_fist_steps(tmp_path, pointmaze, run_fist):
    # The waypoint oracle's episode as `fist evaluate` records it, replayed action by action.
    run_fist("evaluate", "pointmaze", "--oracle", "--demos", pointmaze["demos"], "--starts", 1, "--runs", 1,
             "--seed", 3, "--out", tmp_path, "--quiet", "--trajectories", tmp_path / "episode.h5")
    episode = fist.read_dataset(tmp_path / "episode.h5")
    assert episode["terminals"][-1], "the oracle should reach the goal"
    env = fist.make_env("pointmaze", "left")
    obs, _ = env.reset(seed=3)
    rewards = []
    for t, action in enumerate(episode["actions"]):
        assert obs.tobytes() == episode["observations"][t].tobytes(), f"step {t}"
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        assert not truncated
        assert terminated == (t == len(episode["actions"]) - 1)
    assert rewards[-1] == 1.0 and sum(rewards) == 1.0
    assert info["metrics"]["success"] == 1.0 and info["steps"] == len(rewards)
    with pytest.raises(ValueError, match="episode has ended"):
        env.step(np.zeros(2))


def test_episodes_are_truncated_at_the_cap():
    env = fist.make_env("pointmaze", max_episode_steps=3)
    env.reset(seed=0)
    flags = [env.step(np.zeros(2))[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]


def test_reset_without_a_seed_goes_on_with_the_seeds_sequence():
    a, b = fist.make_env("pointmaze"), fist.make_env("pointmaze")
    starts_a = [a.reset(seed=5)[1]["start"].tolist()] + [a.reset()[1]["start"].tolist() for _ in range(2)]
    starts_b = [b.reset(seed=5)[1]["start"].tolist()] + [b.reset()[1]["start"].tolist() for _ in range(2)]
    assert starts_a == starts_b and starts_a[0] != starts_a[1]


def test_a_given_start_and_a_saved_state():
    env = fist.make_env("pointmaze")
    obs, _ = env.reset(options={"start": [1.0, 1.0, 0.0, 0.0]})
    assert obs.tolist() == [1.0, 1.0, 0.0, 0.0]
    env.step([1.0, 0.0])
    saved = env.state()
    after = env.step([0.0, 1.0])[0]
    env.set_state(saved)
    assert env.step([0.0, 1.0])[0].tobytes() == after.tobytes()


def test_antmaze_steps():
    env = fist.make_env("antmaze", "left")
    obs, _ = env.reset(seed=1)
    assert (env.observation_size, env.action_size) == (29, 8) and obs.shape == (29,)
    obs, reward, terminated, truncated, info = env.step(np.zeros(8))
    assert obs.shape == (29,) and reward == 0.0 and not terminated and set(info["metrics"]) >= {"success", "fell"}


def test_the_kitchen_steps():
    kitchen_model_or_skip()
    env = fist.make_env("kitchen")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (60,) and env.action_size == 9 and env.reward_metric == "subtasks"
    assert env.step(np.zeros(9))[1] == 0.0


def test_a_wrong_action_shape_names_it():
    env = fist.make_env("pointmaze")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"step: action: expected shape \(2,\), got \(3,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"action\[1\] is nan"):
        env.step([0.0, float("nan")])
    with pytest.raises(ValueError, match=r"options\['start'\]: expected shape \(4,\)"):
        env.reset(options={"start": [1.0]})


def test_stepping_before_reset_is_an_error():
    with pytest.raises(ValueError, match="call reset"):
        fist.make_env("pointmaze").step(np.zeros(2))


def test_unknown_tasks_variants_and_settings_are_named():
    with pytest.raises(fist.Error, match="pointmaze"):
        fist.make_env("nosuchtask")
    with pytest.raises(fist.Error, match="'middle'"):
        fist.make_env("pointmaze", "middle")
    with pytest.raises(ValueError, match="unknown setting 'layuot'.*layout"):
        fist.make_env("pointmaze", layuot="large")


def kitchen_model_or_skip():
    if not os.environ.get("FIST_KITCHEN_MODEL_DIR"):
        why = "the D4RL kitchen model was not found: set FIST_KITCHEN_MODEL_DIR to a folder in D4RL's d4rl/kitchen/ layout"
        if os.environ.get("CI") in ("true", "1"):
            pytest.fail(why + " (CI=true does not let Kitchen tests skip)")
        pytest.skip(why)


# The properties Gymnasium's env checker holds an environment to (gymnasium/utils/env_checker.py's
# check_env: the spaces, check_reset_return_type, check_reset_seed_determinism,
# check_step_determinism and the close check; passive_env_checker.py's step types), tested here
# without importing gymnasium.
@pytest.mark.parametrize("task", ["pointmaze", "antmaze", "kitchen"])
def test_spaces_seeding_and_step_types_as_gymnasiums_checker_asks(task):
    if task == "kitchen":
        kitchen_model_or_skip()
    env = fist.make_env(task, max_episode_steps=5)
    obs_space, act_space = env.observation_space, env.action_space
    assert obs_space.shape == (env.observation_size,) and act_space.shape == (env.action_size,)
    assert obs_space.dtype == np.float64 and act_space.dtype == np.float64
    np.testing.assert_array_equal(act_space.low, -np.ones(env.action_size))
    np.testing.assert_array_equal(act_space.high, np.ones(env.action_size))
    assert env.metadata["render_modes"] == ["rgb_array"] and env.render_mode is None and env.spec is None
    assert env.metadata["render_fps"] == pytest.approx({"pointmaze": 100.0, "antmaze": 10.0, "kitchen": 12.5}[task])
    assert env.unwrapped is env
    # check_reset_seed_determinism's sequence: reset(seed=123), reset(), again; every observation in
    # the space, the same sequence twice, np_random's state a function of the seed.
    first, info = env.reset(seed=123)
    assert isinstance(info, dict) and first.dtype == np.float64 and first in obs_space
    state_123 = env.np_random.bit_generator.state
    second = env.reset()[0]
    third, fourth = env.reset(seed=123)[0], env.reset()[0]
    assert second in obs_space and third in obs_space and fourth in obs_space
    np.testing.assert_array_equal(first, third)
    np.testing.assert_array_equal(second, fourth)
    env.reset(seed=123)
    assert env.np_random.bit_generator.state == state_123
    env.reset(seed=456)
    assert env.np_random.bit_generator.state != state_123
    # check_step_determinism: the same seed and action give the same step, np_random untouched.
    act_space.seed(123)
    action = act_space.sample()
    env.reset(seed=123)
    step_0 = env.step(action)
    rng_state = env.np_random.bit_generator.state
    env.reset(seed=123)
    step_1 = env.step(action)
    assert env.np_random.bit_generator.state == rng_state
    np.testing.assert_array_equal(step_0[0], step_1[0])
    assert step_0[1:4] == step_1[1:4] and step_0[4] == step_1[4] and step_0[3] is False
    env.reset(seed=3)
    # step's types, until the cap truncates.
    act_space.seed(0)
    for t in range(5):
        obs, reward, terminated, truncated, info = env.step(act_space.sample())
        assert obs.dtype == np.float64 and obs.shape == obs_space.shape and obs in obs_space
        assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
        assert isinstance(info, dict)
        if terminated or truncated:
            break
    assert truncated or terminated
    env.close()
    env.close()  # the checker: closing twice is allowed
    with pytest.raises(ValueError, match="closed"):
        env.reset()


@pytest.mark.parametrize("task", ["pointmaze", "antmaze", "kitchen"])
def test_actions_beyond_the_bounds_are_clipped_to_them(task):
    if task == "kitchen":
        kitchen_model_or_skip()
    beyond = 3.0 * np.linspace(-1.0, 1.0, fist.make_env(task).action_size) + 0.1
    outcomes = []
    for action in (beyond, np.clip(beyond, -1.0, 1.0)):
        env = fist.make_env(task)
        env.reset(seed=1)
        outcomes.append(env.step(action)[0])
    assert not fist.make_env(task).action_space.contains(beyond)
    np.testing.assert_array_equal(outcomes[0], outcomes[1])


def test_a_box_holds_what_lies_within_it_and_samples_there():
    box = fist.make_env("pointmaze").action_space
    assert box.contains(np.array([0.5, -1.0])) and [1, 1] in box
    assert not box.contains(np.array([0.5, 1.5])) and not box.contains(np.array([np.nan, 0.0]))
    assert not box.contains(np.zeros(3)) and not box.contains("ab")
    box.seed(4)
    samples = [box.sample() for _ in range(100)]
    assert all(s in box for s in samples) and len({tuple(s) for s in samples}) == 100
    box.seed(4)
    np.testing.assert_array_equal(box.sample(), samples[0])


def test_the_length_so_far_and_a_target_given_as_numbers():
    env = fist.make_env("pointmaze", "left", max_episode_steps=50)
    env.reset(seed=0)
    assert env.step(np.zeros(2))[4]["metrics"]["length"] == 1.0  # not the cap a failed episode counts
    for target in [(6, 6), [6.0, 6.0], np.array([6.0, 6.0])]:
        assert fist.make_env("pointmaze", "left", target=target).reset(seed=0)[0].shape == (4,)
    with pytest.raises(fist.Error, match=r"target \(100, 100\) lies outside the maze"):
        fist.make_env("pointmaze", "left", target=(100, 100))


@pytest.mark.parametrize("task", ["pointmaze", "antmaze", "kitchen"])
def test_render_draws_the_state_as_an_rgb_array(task):
    if task == "kitchen":
        kitchen_model_or_skip()
    env = fist.make_env(task, render_mode="rgb_array", width=64, height=48)
    assert env.render_mode == "rgb_array"
    env.reset(seed=0)
    frame = env.render()
    # What Gymnasium's render checker asks of rgb_array: (height, width, 3) uint8.
    assert isinstance(frame, np.ndarray) and frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 1.0  # a picture, not a blank
    np.testing.assert_array_equal(env.render(), frame)  # the same state draws the same
    env.set_state(env.state())
    np.testing.assert_array_equal(env.render(), frame)
    if task == "pointmaze":  # the point moves, and so does its picture
        for _ in range(30):
            env.step(np.array([1.0, 1.0]))
        assert not np.array_equal(env.render(), frame)
    assert fist.make_env(task).render() is None  # no render mode: nothing drawn, as in Gymnasium
    with pytest.raises(ValueError, match="render_mode: expected None or 'rgb_array', got 'human'"):
        fist.make_env(task, render_mode="human")


def test_fist_gymnasium_registers_the_tasks_or_says_how_to_get_gymnasium():
    try:
        import gymnasium
    except ImportError:  # as on Debian, which packages no gymnasium: the module says what to install
        with pytest.raises(ImportError, match=r"needs the gymnasium package \(`pip install gymnasium`"):
            importlib.import_module("fist.gymnasium")
        assert fist.make_env("pointmaze").action_space.shape == (2,)  # the rest of fist is unaffected
        return
    fist_gymnasium = importlib.import_module("fist.gymnasium")
    from gymnasium.utils.env_checker import check_env
    assert "fist/PointMaze-Left-v0" in fist_gymnasium.ids and "fist/AntMaze-Bottom-v0" in fist_gymnasium.ids
    env = gymnasium.make("fist/PointMaze-Left-v0")
    assert env.spec.max_episode_steps == fist.episode_steps("pointmaze")
    check_env(env.unwrapped)
