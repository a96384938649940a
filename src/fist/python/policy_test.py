"""fist.Policy: the FIST policy inside a Python loop acts as `fist evaluate` does."""
import numpy as np
import pytest

import fist


@pytest.fixture(scope="module")
def policy_args(pointmaze):
    return dict(skills=pointmaze["skills"], demos=pointmaze["demos"], distance_model=pointmaze["distance"])


def test_actions_from_python_equal_the_evaluations(tmp_path, pointmaze, policy_args, run_fist):
    run_fist("evaluate", "pointmaze", "--skills", pointmaze["skills"], "--distance-model", pointmaze["distance"],
             "--demos", pointmaze["demos"], "--starts", 1, "--runs", 1, "--seed", 4, "--max-steps", 60, "--mean-z",
             "--out", tmp_path, "--quiet", "--trajectories", tmp_path / "episode.h5")
    episode = fist.read_dataset(tmp_path / "episode.h5")
    env = fist.make_env("pointmaze", "left")
    policy = fist.Policy(**policy_args, mean_z=True)
    obs, _ = env.reset(seed=4)
    policy.reset(seed=0)
    for t, recorded in enumerate(episode["actions"]):
        action = policy.act(obs)
        assert action.tobytes() == recorded.tobytes(), f"step {t}"
        obs = env.step(action)[0]
    assert len(episode["actions"]) == 60


def test_sampled_skills_follow_the_seed(policy_args):
    policy = fist.Policy(**policy_args)
    obs = np.array([1.0, 1.0, 0.0, 0.0])

    def episode(seed):
        policy.reset(seed=seed)
        return [policy.act(obs).tolist() for _ in range(3)]

    assert episode(1) == episode(1)
    assert episode(1) != episode(2)


def test_a_batch_acts_as_its_rows_alone(policy_args):
    observations = np.array([[1.0, 1.0, 0.0, 0.0], [3.0, 5.0, 0.5, 0.0], [6.0, 9.0, 0.0, -1.0]])
    batched = fist.Policy(**policy_args, mean_z=True, max_batch=3).act_batch(observations)
    single = fist.Policy(**policy_args, mean_z=True)
    for row, obs in enumerate(observations):
        single.reset(seed=0)
        np.testing.assert_allclose(batched[row], single.act(obs), rtol=0, atol=1e-6)


def test_out_is_written_in_place(policy_args):
    policy = fist.Policy(**policy_args, mean_z=True)
    out = np.empty(2)
    assert policy.act(np.array([1.0, 1.0, 0.0, 0.0]), out=out) is out
    with pytest.raises(ValueError, match=r"act: out: expected a writable C-contiguous float64 array of shape \(2,\)"):
        policy.act(np.array([1.0, 1.0, 0.0, 0.0]), out=np.empty(2, dtype=np.float32))


def test_euclidean_lookup_needs_no_distance_model(pointmaze):
    policy = fist.Policy(pointmaze["skills"], fist.read_dataset(pointmaze["demos"]), lookup="euclidean")
    assert policy.act([1.0, 1.0, 0.0, 0.0]).shape == (2,)
    assert policy.demo_states == len(fist.read_dataset(pointmaze["demos"])["observations"])


def test_a_wrong_observation_shape_names_it(policy_args):
    policy = fist.Policy(**policy_args, max_batch=2)
    with pytest.raises(ValueError, match=r"act: observation: expected shape \(4,\), got \(3,\)"):
        policy.act(np.zeros(3))
    with pytest.raises(ValueError, match=r"act_batch: observations: expected shape \(N, 4\), got \(4,\)"):
        policy.act_batch(np.zeros(4))
    with pytest.raises(ValueError, match=r"3 rows, expected 1..2"):
        policy.act_batch(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="expected a real-valued array"):
        policy.act(np.array(["a", "b", "c", "d"]))


def test_bad_settings_are_named(pointmaze, policy_args):
    with pytest.raises(ValueError, match="needs distance_model"):
        fist.Policy(pointmaze["skills"], pointmaze["demos"])
    with pytest.raises(ValueError, match="lookup: expected 'learned' or 'euclidean'"):
        fist.Policy(**policy_args, lookup="cosine")
    with pytest.raises(fist.Error, match="missing.pt"):
        fist.Policy(pointmaze["skills"].parent / "missing.pt", pointmaze["demos"], lookup="euclidean")
