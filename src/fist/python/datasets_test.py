"""fist.read_dataset / write_dataset / split_episodes."""
import json

import h5py
import numpy as np
import pytest

import fist


def sample_dataset(dtype, rows=50, seed=0):
    rng = np.random.default_rng(seed)
    terminals = np.zeros(rows, dtype=bool)
    terminals[19] = True
    timeouts = np.zeros(rows, dtype=bool)
    timeouts[34] = True
    return {
        "observations": rng.normal(size=(rows, 4)).astype(dtype),
        "actions": rng.uniform(-1, 1, size=(rows, 2)).astype(dtype),
        "rewards": rng.normal(size=rows).astype(dtype),
        "terminals": terminals,
        "timeouts": timeouts,
        # float64 values float32 cannot hold: kept as float64 even in a float32 file.
        "infos/goal": rng.normal(size=(rows, 2)),
        "infos/qpos": rng.normal(size=(rows, 2)).astype(dtype),
    }


def assert_bit_exact(a, b):
    assert sorted(a) == sorted(b)
    for key in a:
        assert a[key].dtype == b[key].dtype, key
        assert a[key].shape == b[key].shape, key
        assert a[key].tobytes() == b[key].tobytes(), key


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_a_dataset_round_trips_bit_exact(tmp_path, dtype):
    data = sample_dataset(dtype)
    fist.write_dataset(tmp_path / "d.h5", data)
    assert_bit_exact(data, fist.read_dataset(tmp_path / "d.h5"))


def test_a_gzip_file_round_trips_bit_exact(tmp_path):
    data = sample_dataset(np.float32)
    fist.write_dataset(str(tmp_path / "d.h5"), data, gzip=True)
    assert_bit_exact(data, fist.read_dataset(str(tmp_path / "d.h5")))


def test_a_file_written_from_python_is_read_by_the_command_line(tmp_path, run_fist):
    fist.write_dataset(tmp_path / "d.h5", sample_dataset(np.float32))
    out = run_fist("dataset", "info", tmp_path / "d.h5")
    assert "rows:         50 (stored as float32)" in out
    assert "episodes:     3," in out and "infos:        goal (2), qpos (2)" in out


def test_a_file_written_by_fist_reads_as_the_d4rl_keys(pointmaze):
    demos = fist.read_dataset(pointmaze["demos"])
    assert {"observations", "actions", "rewards", "terminals", "timeouts"} <= set(demos)
    assert demos["observations"].shape[1] == 4 and demos["actions"].shape[1] == 2
    assert demos["terminals"].dtype == bool
    without_infos = fist.read_dataset(pointmaze["demos"], load_infos=False)
    assert not [k for k in without_infos if k.startswith("infos/")]


def test_episodes_split_on_terminals_and_timeouts():
    episodes = fist.split_episodes(sample_dataset(np.float32))
    assert episodes.tolist() == [[0, 20], [20, 35], [35, 50]]
    assert fist.split_episodes(sample_dataset(np.float32), on_timeouts=False).tolist() == [[0, 20], [20, 50]]


def test_the_demos_split_into_their_episodes(pointmaze):
    assert len(fist.split_episodes(fist.read_dataset(pointmaze["demos"]))) == 3


def test_a_missing_key_is_named(tmp_path):
    data = sample_dataset(np.float32)
    del data["actions"]
    with pytest.raises(ValueError, match="missing key 'actions'"):
        fist.write_dataset(tmp_path / "d.h5", data)


def test_rows_that_disagree_are_named_with_the_expected_shape(tmp_path):
    data = sample_dataset(np.float32)
    data["actions"] = data["actions"][:40]
    with pytest.raises(ValueError, match=r"'actions': expected shape \(50, N\), got \(40, 2\)"):
        fist.write_dataset(tmp_path / "d.h5", data)


def test_a_wrong_dtype_is_named(tmp_path):
    data = sample_dataset(np.float32)
    data["observations"] = data["observations"].astype(np.int32)
    with pytest.raises(ValueError, match="'observations' must be float32 or float64"):
        fist.write_dataset(tmp_path / "d.h5", data)
    data = sample_dataset(np.float32)
    data["actions"] = data["actions"].astype(np.float64)
    with pytest.raises(ValueError, match="'actions' is float64 but 'observations' is float32"):
        fist.write_dataset(tmp_path / "d.h5", data)


def test_an_unknown_key_is_named(tmp_path):
    data = sample_dataset(np.float32)
    data["action"] = data["actions"]
    with pytest.raises(ValueError, match="unknown key 'action'"):
        fist.write_dataset(tmp_path / "d.h5", data)


def test_flags_other_than_zero_and_one_are_refused(tmp_path):
    data = sample_dataset(np.float32)
    data["terminals"] = np.full(50, 2.0)
    with pytest.raises(ValueError, match="'terminals' must hold 0/1"):
        fist.write_dataset(tmp_path / "d.h5", data)


def test_a_missing_file_raises_fist_error_naming_it(tmp_path):
    with pytest.raises(fist.Error, match="nope.h5"):
        fist.read_dataset(tmp_path / "nope.h5")
    assert issubclass(fist.Error, ValueError)


# ---- Minari ----
# Minari's HDF5 storage (minari/dataset/_storages/hdf5_storage.py, docs/data.md): a folder
# <id>/data with main_data.hdf5 (a group episode_<i> per episode, attributes id, seed and
# total_steps; a dictionary observation as a group of (T+1, ...) datasets; actions, rewards,
# terminations, truncations (T); infos) and metadata.json (spaces serialised as JSON strings).

def write_minari_like_minari(folder, episodes, dataset_id):
    """Writes `episodes` (dicts of observations dict, actions, rewards, terminations, truncations)
    the way Minari's storage does: chunked, resizable datasets, bools as h5py bools."""
    data = folder / "data"
    data.mkdir(parents=True)
    box = lambda n: {"type": "Box", "dtype": "float64", "shape": [n], "low": [-np.inf] * n, "high": [np.inf] * n}
    with h5py.File(data / "main_data.hdf5", "w", track_order=True) as f:
        for i, e in enumerate(episodes):
            g = f.create_group(f"episode_{i}")
            g.attrs["id"] = i
            g.attrs["seed"] = 100 + i
            g.attrs["total_steps"] = len(e["rewards"])
            obs = g.create_group("observations")
            for key, value in e["observations"].items():
                if isinstance(value, dict):
                    sub = obs.create_group(key)
                    for k2, v2 in value.items():
                        sub.create_dataset(k2, data=v2, chunks=True, maxshape=(None, *v2.shape[1:]))
                else:
                    obs.create_dataset(key, data=value, chunks=True, maxshape=(None, *value.shape[1:]))
            for key in ("actions", "rewards", "terminations", "truncations"):
                g.create_dataset(key, data=e[key], chunks=True, maxshape=(None, *e[key].shape[1:]))
            g.create_group("infos").create_dataset("success", data=np.zeros(len(e["rewards"]) + 1, bool))
    space = {"type": "Dict", "subspaces": {"observation": box(4), "achieved_goal": box(2),
                                           "desired_goal": {"type": "Dict", "subspaces": {"kettle": box(2), "burner": box(1)}}}}
    metadata = {"total_episodes": len(episodes), "total_steps": sum(len(e["rewards"]) for e in episodes),
                "data_format": "hdf5", "observation_space": json.dumps(space),
                "action_space": json.dumps({"type": "Box", "dtype": "float32", "shape": [2], "low": [-1.0, -1.0], "high": [1.0, 1.0]}),
                "dataset_id": dataset_id, "minari_version": "0.5.3"}
    (data / "metadata.json").write_text(json.dumps(metadata))


def goal_episodes(rng, lengths):
    out = []
    for T in lengths:
        out.append({
            "observations": {"observation": rng.normal(size=(T + 1, 4)), "achieved_goal": rng.normal(size=(T + 1, 2)),
                             "desired_goal": {"kettle": rng.normal(size=(T + 1, 2)), "burner": rng.normal(size=(T + 1,))}},
            "actions": rng.uniform(-1, 1, size=(T, 2)).astype(np.float32),
            "rewards": rng.normal(size=T), "terminations": np.arange(T) == T - 1 if T == 3 else np.zeros(T, bool),
            "truncations": np.zeros(T, bool) if T == 3 else np.arange(T) == T - 1})
    return out


def test_a_minari_folder_with_dictionary_observations_reads_with_default_and_chosen_keys(tmp_path):
    rng = np.random.default_rng(1)
    episodes = goal_episodes(rng, [3, 5])
    write_minari_like_minari(tmp_path / "toy-v1", episodes, "D4RL/antmaze/toy-v1")
    d = fist.read_dataset(tmp_path / "toy-v1")
    # D4RL's antmaze order: achieved_goal (x, y), then observation.
    assert d["observation_keys"] == [("achieved_goal", 2), ("observation", 4)]
    assert d["dataset_id"] == "D4RL/antmaze/toy-v1"
    expected = np.concatenate([np.hstack([e["observations"]["achieved_goal"][:-1], e["observations"]["observation"][:-1]])
                               for e in episodes])
    assert d["observations"].tobytes() == expected.tobytes()
    finals = np.stack([np.hstack([e["observations"]["achieved_goal"][-1], e["observations"]["observation"][-1]]) for e in episodes])
    assert d["final_observations"].tobytes() == finals.tobytes()
    # One precision per dataset: float64 observations make the float32 actions float64 too, exactly.
    assert d["actions"].dtype == np.float64
    assert np.array_equal(d["actions"], np.concatenate([e["actions"] for e in episodes]))
    assert list(np.flatnonzero(d["terminals"])) == [2] and list(np.flatnonzero(d["timeouts"])) == [7]

    chosen = fist.read_dataset(tmp_path / "toy-v1" / "data" / "main_data.hdf5",
                               observation_keys=["observation", "desired_goal"])
    # A group key takes its datasets in name order: burner (1), then kettle (2).
    assert chosen["observation_keys"] == [("observation", 4), ("desired_goal", 3)]
    e = episodes[1]
    row = np.hstack([e["observations"]["observation"][2], e["observations"]["desired_goal"]["burner"][2],
                     e["observations"]["desired_goal"]["kettle"][2]])
    assert chosen["observations"][3 + 2].tobytes() == row.tobytes()
    with pytest.raises(fist.Error, match="observation key 'goal'.*'achieved_goal'"):
        fist.read_dataset(tmp_path / "toy-v1", observation_keys=["goal"])


def test_metadata_json_that_disagrees_with_the_file_is_named(tmp_path):
    write_minari_like_minari(tmp_path / "toy-v1", goal_episodes(np.random.default_rng(2), [3]), "mine/toy-v1")
    path = tmp_path / "toy-v1" / "data" / "metadata.json"
    metadata = json.loads(path.read_text())
    metadata["total_steps"] = 4
    path.write_text(json.dumps(metadata))
    with pytest.raises(fist.Error, match="metadata.json: key 'total_steps' says 4 but .* holds 3 steps"):
        fist.read_dataset(tmp_path / "toy-v1")


def test_a_minari_folder_written_by_fist_reads_back_bit_exact_and_has_minaris_layout(tmp_path):
    data = sample_dataset(np.float32)
    data["timeouts"][-1] = True  # a Minari episode's last step always ends it
    episodes = fist.split_episodes(data)
    data["final_observations"] = np.random.default_rng(3).normal(size=(len(episodes), 4)).astype(np.float32)
    data["observation_keys"] = [("observation", 3), ("desired_goal", 1)]
    fist.write_dataset(tmp_path / "fist-toy-v2", data, layout="minari", action_low=[-1, -1], action_high=[1, 1])
    back = fist.read_dataset(tmp_path / "fist-toy-v2")
    assert back.pop("dataset_id") == "fist-toy-v2"
    assert back.pop("observation_keys") == data.pop("observation_keys")
    assert_bit_exact(data, back)

    with h5py.File(tmp_path / "fist-toy-v2" / "data" / "main_data.hdf5", "r") as f:
        assert sorted(f.keys()) == ["episode_0", "episode_1", "episode_2"]
        g = f["episode_1"]
        assert g.attrs["id"] == 1 and g.attrs["total_steps"] == 15
        assert g["observations"]["observation"].shape == (16, 3)
        assert g["observations"]["desired_goal"].shape == (16, 1)
        assert g["observations"]["observation"].maxshape == (None, 3)
        assert g["actions"].shape == (15, 2) and g["rewards"].dtype == np.float64
        assert g["terminations"].dtype == bool and g["truncations"][-1]
        assert g["observations"]["observation"][15].tobytes() == data["final_observations"][1, :3].tobytes()
    metadata = json.loads((tmp_path / "fist-toy-v2" / "data" / "metadata.json").read_text())
    assert (metadata["total_episodes"], metadata["total_steps"], metadata["data_format"]) == (3, 50, "hdf5")
    assert metadata["minari_version"] in {"0.5.0", "0.5.1", "0.5.2", "0.5.3"}
    space = json.loads(metadata["observation_space"])
    assert space["type"] == "Dict" and space["subspaces"]["observation"]["shape"] == [3]
    assert json.loads(metadata["action_space"])["high"] == [1.0, 1.0]


def test_writing_minari_without_final_observations_says_what_to_do(tmp_path):
    data = sample_dataset(np.float64)
    with pytest.raises(fist.Error, match="final observations.*drop_last_step"):
        fist.write_dataset(tmp_path / "m", data, layout="minari")
    fist.write_dataset(tmp_path / "m", data, layout="minari", drop_last_step=True)
    assert len(fist.read_dataset(tmp_path / "m")["rewards"]) == 50 - 3
    with pytest.raises(ValueError, match="layout must be 'd4rl' or 'minari'"):
        fist.write_dataset(tmp_path / "x", data, layout="rlds")
