"""A model, demos or data of another task are refused before the first step, naming the file, the task
and both sizes, from the command line and from Python alike; the interpreter survives."""
import subprocess

import numpy as np
import pytest

import fist


def with_extra_columns(dataset, columns):
    """The dataset with `columns` more observation values (a 6-d state where PointMaze has 4)."""
    out = dict(dataset)
    obs = dataset["observations"]
    out["observations"] = np.concatenate([obs, np.zeros((len(obs), columns), obs.dtype)], axis=1)
    final = dataset["final_observations"]  # one per episode, as wide as the observations
    out["final_observations"] = np.concatenate([final, np.zeros((len(final), columns), final.dtype)], axis=1)
    return out


@pytest.fixture(scope="module")
def six_d(tmp_path_factory, pointmaze):
    """A skill model trained on 6-d states, and 6-d demos to go with it."""
    d = tmp_path_factory.mktemp("six_d")
    fist.write_dataset(d / "data.h5", with_extra_columns(fist.read_dataset(pointmaze["data"]), 2))
    fist.write_dataset(d / "demos.h5", with_extra_columns(fist.read_dataset(pointmaze["demos"]), 2))
    fist.train_skills(data=d / "data.h5", out=d / "skills", steps=3, batch=32, quiet=True)
    return {"skills": d / "skills" / "model.pt", "demos": d / "demos.h5"}


@pytest.fixture(scope="module")
def ant_demos(tmp_path_factory):
    """Demos shaped as AntMaze's (29 observation values, 8 actions)."""
    path = tmp_path_factory.mktemp("ant") / "demos.h5"
    rng = np.random.default_rng(0)
    rows = 30
    timeouts = np.zeros(rows, bool)
    timeouts[-1] = True
    fist.write_dataset(path, {"observations": rng.normal(size=(rows, 29)), "actions": rng.normal(size=(rows, 8)),
                              "timeouts": timeouts})
    return path


def evaluate_args(skills, demos, out):
    return ["--skills", skills, "--demos", demos, "--lookup", "euclidean", "--starts", 1, "--runs", 1,
            "--max-steps", 5, "--out", out, "--quiet"]


def test_a_6d_model_on_pointmaze_is_refused_by_the_command_line(tmp_path, six_d, pointmaze, fist_executable):
    done = subprocess.run([fist_executable, "evaluate", "pointmaze",
                           *map(str, evaluate_args(six_d["skills"], pointmaze["demos"], tmp_path / "out"))],
                          capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert str(six_d["skills"]) in done.stderr and "PointMaze" in done.stderr
    assert "observations of 6 values" in done.stderr and "observations of 4 values" in done.stderr
    assert not (tmp_path / "out" / "eval.json").exists()


def test_6d_demos_on_pointmaze_are_refused_naming_them(tmp_path, six_d, fist_executable):
    done = subprocess.run([fist_executable, "evaluate", "pointmaze",
                           *map(str, evaluate_args(six_d["skills"], six_d["demos"], tmp_path))],
                          capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert str(six_d["demos"]) in done.stderr and "observations of 6 values" in done.stderr


def test_a_6d_model_on_pointmaze_is_refused_by_python_and_the_interpreter_survives(tmp_path, six_d, pointmaze):
    with pytest.raises(fist.Error, match=r"observations of 6 values.*PointMaze.*observations of 4 values") as caught:
        fist.evaluate("pointmaze", skills=six_d["skills"], demos=pointmaze["demos"], lookup="euclidean", starts=1,
                      runs=1, max_steps=5, out=tmp_path, quiet=True)
    assert str(six_d["skills"]) in str(caught.value)
    # Still running, and still able to evaluate.
    fist.evaluate("pointmaze", oracle=True, demos=pointmaze["demos"], starts=1, runs=1, max_steps=5, out=tmp_path,
                  quiet=True)
    assert (tmp_path / "eval.json").is_file()


def test_a_pointmaze_model_on_antmaze_is_refused(tmp_path, pointmaze, ant_demos, fist_executable):
    args = evaluate_args(pointmaze["skills"], ant_demos, tmp_path)
    done = subprocess.run([fist_executable, "evaluate", "antmaze", *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert str(pointmaze["skills"]) in done.stderr and "AntMaze" in done.stderr
    assert "observations of 4 values and actions of 2" in done.stderr
    assert "observations of 29 values and actions of 8" in done.stderr
    with pytest.raises(fist.Error, match="AntMaze"):
        fist.evaluate("antmaze", skills=pointmaze["skills"], demos=ant_demos, lookup="euclidean", starts=1, runs=1,
                      max_steps=5, out=tmp_path, quiet=True)
    assert not (tmp_path / "eval.json").exists()


def test_a_directory_or_a_file_of_another_kind_as_a_model_is_one_clear_line(tmp_path, pointmaze, fist_executable):
    not_a_model = tmp_path / "notes.txt"
    not_a_model.write_text("not a model\n")
    for model, expected in [(pointmaze["skills"].parent, "is a directory, not a model file"),
                            (not_a_model, "cannot read model file")]:
        done = subprocess.run([fist_executable, "evaluate", "pointmaze",
                               *map(str, evaluate_args(model, pointmaze["demos"], tmp_path))],
                              capture_output=True, text=True)
        assert done.returncode == 1, done.stderr
        assert done.stderr.count("\n") == 1, done.stderr  # one line, no libtorch backtrace
        assert str(model) in done.stderr and expected in done.stderr
    with pytest.raises(fist.Error, match="is a directory"):
        fist.Policy(skills=pointmaze["skills"].parent, demos=pointmaze["demos"], lookup="euclidean")


def test_python_policy_refuses_demos_of_another_size_naming_both(six_d, pointmaze):
    with pytest.raises(fist.Error, match=r"demos .*observations of 6 values.*reads 4"):
        fist.Policy(skills=pointmaze["skills"], demos=six_d["demos"], lookup="euclidean")


def test_python_skill_networks_refuse_a_distance_model_of_another_size(six_d, pointmaze):
    with pytest.raises(fist.Error, match=r"distance model reads states of 4 values.*states of 6"):
        fist.SkillNetworks(six_d["skills"], distance_model=pointmaze["distance"])


def test_the_horizon_is_the_models_own_and_another_is_refused(pointmaze, fist_executable, tmp_path):
    policy = fist.Policy(skills=pointmaze["skills"], demos=pointmaze["demos"], lookup="euclidean")
    assert policy.horizon == 10
    with pytest.raises(fist.Error, match=r"H = 4 steps.*windows of H = 10"):
        fist.Policy(skills=pointmaze["skills"], demos=pointmaze["demos"], lookup="euclidean", horizon=4)
    done = subprocess.run([fist_executable, "evaluate", "pointmaze", "--horizon", "4",
                           *map(str, evaluate_args(pointmaze["skills"], pointmaze["demos"], tmp_path))],
                          capture_output=True, text=True)
    assert done.returncode == 1 and "windows of H = 10" in done.stderr, done.stderr


def test_a_non_finite_observation_raises(pointmaze):
    policy = fist.Policy(skills=pointmaze["skills"], demos=pointmaze["demos"], lookup="euclidean", max_batch=2)
    policy.reset(seed=0)
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError, match="index 2 is not finite"):
            policy.act(np.array([1.0, 1.0, bad, 0.0]))
        with pytest.raises(ValueError, match="row 1, index 0 is not finite"):
            policy.act_batch(np.array([[1.0, 1.0, 0.0, 0.0], [bad, 1.0, 0.0, 0.0]]))
    assert np.all(np.isfinite(policy.act(np.array([1.0, 1.0, 0.0, 0.0]))))
