"""Model files are TorchScript archives that PyTorch reads: names and shapes as docs/python.md
lists them, and a decoder rebuilt from them in PyTorch acts as fist's."""
import json
import subprocess
import sys

import numpy as np
import pytest

import torch  # Debian's python3-torch, which scripts/install-deps.sh installs

import fist
from conftest import SOURCE_DIR

sys.path.insert(0, str(SOURCE_DIR / "examples"))
import skill_decoder_pytorch  # noqa: E402


def test_a_skill_model_file_reads_in_pytorch_with_the_documented_names(pointmaze):
    archive = torch.jit.load(str(pointmaze["skills"]))
    assert archive.kind == "skill_model"
    config = json.loads(archive.config)
    S, A, Z = config["state_dim"], config["action_dim"], config["latent_dim"]
    weights = archive.state_dict()
    assert weights["model.decoder.mlp.input.weight"].shape == (config["decoder_hidden"], S + Z)
    assert weights["model.decoder.mlp.output.weight"].shape == (A, config["decoder_hidden"])
    assert weights["model.inverse.mlp.input.weight"].shape == (config["inverse_hidden"], 2 * S)
    assert weights["model.inverse.mlp.output.weight"].shape == (2 * Z, config["inverse_hidden"])
    assert weights["model.encoder.lstm.weight_ih_l0"].shape == (4 * config["encoder_hidden"],
                                                                  config["encoder_step_width"])
    blocks = {k.split(".")[3] for k in weights if k.startswith("model.decoder.mlp.block")}
    assert len(blocks) == 2 * config["decoder_blocks"]  # blockK_linear and blockK_norm


def test_a_distance_model_file_reads_in_pytorch(pointmaze):
    archive = torch.jit.load(str(pointmaze["distance"]))
    assert archive.kind == "distance_model"
    assert any(k.startswith("model.") for k in archive.state_dict())


def test_the_decoder_in_pytorch_matches_fists(pointmaze):
    difference, scale, _ = skill_decoder_pytorch.compare(str(pointmaze["skills"]), rows=512)
    assert scale < 10 and difference <= 1e-5


def test_the_example_script_runs(pointmaze):
    done = subprocess.run([sys.executable, str(SOURCE_DIR / "examples" / "skill_decoder_pytorch.py"),
                           str(pointmaze["skills"])], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "match: within 1e-5" in done.stdout


def test_skill_networks_check_their_inputs(pointmaze):
    nets = fist.SkillNetworks(pointmaze["skills"], pointmaze["distance"])
    states = np.zeros((5, nets.state_dim), dtype=np.float32)
    mu, log_sigma = nets.inverse(states, states)
    assert mu.shape == (5, nets.latent_dim) and log_sigma.shape == (5, nets.latent_dim)
    assert nets.embed(states).shape[0] == 5
    with pytest.raises(ValueError, match=r"decode: z: expected shape \(5, 10\), got \(4, 10\)"):
        nets.decode(states, np.zeros((4, 10)))
    with pytest.raises(ValueError, match="prior: the model file holds no such network"):
        nets.prior(states)
