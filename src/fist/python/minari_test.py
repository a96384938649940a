"""Minari folders from the command line: the generators and `fist evaluate --trajectories` write
Minari's layout, `--observation-keys` chooses a dictionary observation's keys, and a training run
records them."""
import json

import h5py
import numpy as np

import fist


def test_maze_demos_written_as_minari_hold_each_episodes_final_observation(run_fist, tmp_path):
    out = tmp_path / "left-demos-v0"
    run_fist("maze", "demos", "--region", "left", "--count", 2, "--format", "minari", "--out", out)
    d = fist.read_dataset(out)
    episodes = fist.split_episodes(d)
    assert d["dataset_id"] == "left-demos-v0" and len(d["final_observations"]) == len(episodes) == 2
    # The same demos as a D4RL file keep the final observations too, and agree with the folder.
    run_fist("maze", "demos", "--region", "left", "--count", 2, "--out", tmp_path / "demos.h5")
    flat = fist.read_dataset(tmp_path / "demos.h5")
    for key in ("observations", "actions", "final_observations"):
        assert flat[key].tobytes() == d[key].tobytes(), key
    with h5py.File(out / "data" / "main_data.hdf5", "r") as f:
        g = f["episode_0"]
        T = int(g.attrs["total_steps"])
        assert g["observations"].shape == (T + 1, 4) and g["actions"].shape == (T, 2)
        # The final observation is where the last action led: within the goal's reach.
        assert g["terminations"][-1]
    metadata = json.loads((out / "data" / "metadata.json").read_text())
    assert json.loads(metadata["action_space"])["low"] == [-1.0, -1.0]
    info = json.loads(run_fist("dataset", "info", out, "--json"))
    assert info["dataset_id"] == "left-demos-v0" and info["final_observations"] is True


def test_evaluation_trajectories_written_as_minari_read_back_as_recorded(run_fist, pointmaze, tmp_path):
    common = ["evaluate", "pointmaze", "--skills", pointmaze["skills"], "--demos", pointmaze["demos"],
              "--lookup", "euclidean", "--starts", 2, "--runs", 1, "--max-steps", 30, "--out", tmp_path / "eval", "--quiet"]
    run_fist(*common, "--trajectories", tmp_path / "episodes.h5")
    run_fist(*common, "--trajectories", tmp_path / "episodes", "--trajectories-format", "minari")
    flat, folder = fist.read_dataset(tmp_path / "episodes.h5"), fist.read_dataset(tmp_path / "episodes")
    assert len(folder["final_observations"]) == 2
    for key in ("observations", "actions", "final_observations", "infos/start"):
        assert flat[key].tobytes() == folder[key].tobytes(), key


def write_dict_minari(folder, rng):
    """Two episodes with dictionary observations, in Minari's layout (without metadata.json)."""
    data = folder / "data"
    data.mkdir(parents=True)
    with h5py.File(data / "main_data.hdf5", "w") as f:
        for i, T in enumerate([40, 60]):
            g = f.create_group(f"episode_{i}")
            g.attrs["id"], g.attrs["total_steps"] = i, T
            g["observations/observation"] = rng.normal(size=(T + 1, 4))
            g["observations/desired_goal"] = np.tile(rng.normal(size=2), (T + 1, 1))
            g["observations/achieved_goal"] = rng.normal(size=(T + 1, 2))
            g["actions"] = rng.uniform(-1, 1, size=(T, 2))
            g["rewards"] = np.zeros(T)
            g["terminations"] = np.zeros(T, bool)
            g["truncations"] = np.arange(T) == T - 1


def test_observation_keys_choose_the_columns_and_the_training_run_records_them(run_fist, tmp_path):
    write_dict_minari(tmp_path / "goals-v0", np.random.default_rng(4))
    default = json.loads(run_fist("dataset", "info", tmp_path / "goals-v0", "--json"))
    assert default["observation_keys"] == [{"key": "observation", "columns": 4}, {"key": "desired_goal", "columns": 2}]
    chosen = json.loads(run_fist("dataset", "info", tmp_path / "goals-v0", "--json", "--observation-keys",
                                 "achieved_goal,observation"))
    assert chosen["observation_dim"] == 6 and chosen["observation_keys"][0]["key"] == "achieved_goal"
    text = run_fist("dataset", "info", tmp_path / "goals-v0", "--observation-keys", "observation")
    assert "4 dimensions from keys observation (4)" in text

    run_fist("train", "skills", "--data", tmp_path / "goals-v0", "--out", tmp_path / "skills", "--steps", 2,
             "--batch", 8, "--observation-keys", "observation", "--quiet")
    config = json.loads((tmp_path / "skills" / "config.json").read_text())
    assert config["inputs"]["observation_keys"] == [["observation", 4]]


def test_antmaze_data_written_as_minari_is_a_folder_beside_the_shards(run_fist, tmp_path):
    run_fist("antmaze", "data", "--episodes", 2, "--rows", 20, "--episodes-per-shard", 1, "--workers", 1,
             "--format", "minari", "--out", tmp_path, "--quiet")
    d = fist.read_dataset(tmp_path / "antmaze_data")
    assert d["observations"].shape == (40, 29) and len(d["final_observations"]) == 2
    assert not (tmp_path / "antmaze_data.h5").exists()
    metadata = json.loads((tmp_path / "antmaze_data" / "data" / "metadata.json").read_text())
    assert json.loads(metadata["action_space"])["high"] == [1.0] * 8
