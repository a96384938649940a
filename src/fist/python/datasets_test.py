"""fist.read_dataset / write_dataset / split_episodes."""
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
