"""Policy bundles (`fist export policy`): fist.Policy.load acts as `fist evaluate` did, and a plain
safetensors reader (json, struct and NumPy) finds the source model's networks and demos in it."""
import json
import struct

import numpy as np
import pytest

import fist


def export(run_fist, pointmaze, out, *flags):
    run_fist("export", "policy", "--skills", pointmaze["skills"], "--distance-model", pointmaze["distance"],
             "--demos", pointmaze["demos"], "--out", out, *flags)
    return out


@pytest.mark.parametrize("mean_z", [True, False], ids=["mean-z", "sampled-z"])
def test_a_bundle_gives_the_evaluations_actions_bit_for_bit(tmp_path, pointmaze, run_fist, mean_z):
    flags = ["--mean-z"] if mean_z else []
    seed, runs = 3, 2
    run_fist("evaluate", "pointmaze", "--skills", pointmaze["skills"], "--distance-model", pointmaze["distance"],
             "--demos", pointmaze["demos"], "--starts", 2, "--runs", runs, "--seed", seed, "--max-steps", 40,
             "--out", tmp_path, "--quiet", "--trajectories", tmp_path / "episodes.h5", *flags)
    episodes = fist.read_dataset(tmp_path / "episodes.h5")
    policy = fist.Policy.load(export(run_fist, pointmaze, tmp_path / "policy.safetensors", *flags))
    episode_of = (episodes["infos/start"][:, 0] * runs + episodes["infos/run"][:, 0]).astype(int)
    assert sorted(set(episode_of)) == [0, 1, 2, 3]
    for e in range(4):
        rows = np.flatnonzero(episode_of == e)
        policy.reset(seed=fist.derive_seed(seed, e))  # as the evaluation seeds episode e
        for r in rows:
            action = policy.act(episodes["observations"][r])
            assert action.tobytes() == episodes["actions"][r].tobytes(), f"episode {e}, row {r}"


def read_safetensors(path):
    """A plain reader of the format: the header's length, the JSON header, the raw tensors."""
    raw = path.read_bytes()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n])
    metadata = header.pop("__metadata__")
    dtypes = {"F32": "<f4", "I64": "<i8"}
    tensors = {}
    for name, t in header.items():
        begin, end = t["data_offsets"]
        tensors[name] = np.frombuffer(raw[8 + n + begin:8 + n + end], dtype=dtypes[t["dtype"]]).reshape(t["shape"])
    return tensors, metadata


def mlp(tensors, prefix, layers, x):
    for i, layer in enumerate(layers):
        x = x @ tensors[f"{prefix}.{i}.weight"].T + tensors[f"{prefix}.{i}.bias"]
        if layer["activation"] == "leaky_relu":
            x = np.where(x > 0, x, layer["slope"] * x)
        elif layer["activation"] == "relu":
            x = np.maximum(x, 0)
    return x


def test_a_plain_safetensors_reader_finds_the_models_networks_and_demos(tmp_path, pointmaze, run_fist):
    tensors, metadata = read_safetensors(export(run_fist, pointmaze, tmp_path / "policy.safetensors"))
    assert metadata["format"] == "fist-policy" and metadata["format_version"] == "1"
    settings = json.loads(metadata["policy"])
    S, A, Z = settings["state_dim"], settings["action_dim"], settings["latent_dim"]
    assert (S, A) == (4, 2) and settings["lookup"] == "learned" and settings["z_from"] == "inverse"
    assert set(settings["networks"]) == {"decoder", "inverse", "distance_encoder"}
    assert json.loads(metadata["sources"])["skills"]["path"] == str(pointmaze["skills"])
    assert metadata["code_version"] == fist.__version__
    # The demos: every state of the demo file, in order, and each demo's length.
    demos = fist.read_dataset(pointmaze["demos"])
    np.testing.assert_array_equal(tensors["demos.states"], demos["observations"].astype(np.float32))
    assert tensors["demos.lengths"].sum() == len(demos["observations"])
    assert len(tensors["demos.lengths"]) == len(fist.split_episodes(demos))
    # The networks, run in NumPy from the file alone, against the source model's.
    nets = fist.SkillNetworks(pointmaze["skills"], pointmaze["distance"])
    rng = np.random.default_rng(0)
    s = rng.normal(size=(16, S)).astype(np.float32) * 3
    z = rng.normal(size=(16, Z)).astype(np.float32)
    g = rng.normal(size=(16, S)).astype(np.float32) * 3
    layers = settings["networks"]
    np.testing.assert_allclose(mlp(tensors, "decoder", layers["decoder"], np.hstack([s, z])), nets.decode(s, z),
                               rtol=1e-4, atol=1e-4)
    mu, _ = nets.inverse(s, g)
    np.testing.assert_allclose(mlp(tensors, "inverse", layers["inverse"], np.hstack([s, g]))[:, :Z], mu,
                               rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(tensors["demos.embeddings"], nets.embed(tensors["demos.states"]), rtol=1e-4, atol=1e-4)
    assert tensors["decoder.0.weight"].shape == (tensors["decoder.0.bias"].shape[0], S + Z)


def test_a_bad_bundle_raises_naming_the_file(tmp_path, pointmaze, run_fist):
    path = export(run_fist, pointmaze, tmp_path / "policy.safetensors")
    truncated = tmp_path / "truncated.safetensors"
    truncated.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(fist.Error, match="truncated.safetensors.*truncated"):
        fist.Policy.load(truncated)
    policy = fist.Policy.load(path)
    with pytest.raises(ValueError, match=r"act: observation"):
        policy.act(np.zeros(3))
