#!/usr/bin/env python3
"""Runs a fist skill decoder in plain PyTorch and checks it against fist's own.

A fist model file (model.pt of `fist train skills` or `fist finetune`) is a TorchScript archive:
torch.jit.load() reads it, its `kind` and `config` attributes say what it holds (config is the
model's settings as JSON) and its state_dict() holds the weights under the names docs/python.md
lists. This script rebuilds the skill decoder pi(a | s, z) from those weights as an ordinary
torch.nn module, runs it on random states and skills, and compares the actions with
fist.SkillNetworks(...).decode (the networks fist's control loop runs).

usage: PYTHONPATH=build/python python3 examples/skill_decoder_pytorch.py MODEL.pt [--rows N]
"""
import argparse
import json
import sys

import numpy as np
import torch


def block_mlp(weights, prefix, slope):
    """The BlockMlp of docs/python.md: Linear + LeakyReLU, blocks of Linear (no bias) + BatchNorm1d +
    LeakyReLU, then Linear; weights[prefix + name] holds each parameter."""
    def linear(name, bias=True):
        w = weights[prefix + name + ".weight"]
        layer = torch.nn.Linear(w.shape[1], w.shape[0], bias=bias)
        layer.weight.data.copy_(w)
        if bias:
            layer.bias.data.copy_(weights[prefix + name + ".bias"])
        return layer

    layers = [linear("input"), torch.nn.LeakyReLU(slope)]
    block = 0
    while prefix + f"block{block}_linear.weight" in weights:
        norm_name = prefix + f"block{block}_norm."
        norm = torch.nn.BatchNorm1d(weights[norm_name + "weight"].shape[0])
        for key in ("weight", "bias", "running_mean", "running_var", "num_batches_tracked"):
            getattr(norm, key).data.copy_(weights[norm_name + key])
        layers += [linear(f"block{block}_linear", bias=False), norm, torch.nn.LeakyReLU(slope)]
        block += 1
    layers.append(linear("output"))
    return torch.nn.Sequential(*layers).eval()


def load_decoder(model_path):
    """(decoder, config): the skill decoder of a fist model file as a torch module taking cat(s, z)."""
    archive = torch.jit.load(model_path, map_location="cpu")
    if archive.kind != "skill_model":
        raise ValueError(f"{model_path}: holds a {archive.kind}, expected a skill_model")
    config = json.loads(archive.config)
    weights = archive.state_dict()
    return block_mlp(weights, "model.decoder.mlp.", config["leaky_slope"]), config


def compare(model_path, rows=256, seed=0):
    """How far fist's decoder actions are from PyTorch's on random (state, z) rows:
    (largest absolute difference, largest |action|, PyTorch float32's own largest error against the
    same network in float64). Both sides compute in float32 (fist with BatchNorm folded into the
    linear layers), so they agree to float32 rounding of the activations: 1e-5 relative to the
    actions' scale."""
    import fist

    decoder, config = load_decoder(model_path)
    rng = np.random.default_rng(seed)
    states = rng.normal(size=(rows, config["state_dim"])).astype(np.float32)
    z = rng.normal(size=(rows, config["latent_dim"])).astype(np.float32)
    inputs = torch.from_numpy(np.concatenate([states, z], axis=1))
    with torch.no_grad():
        pytorch_actions = decoder(inputs).numpy()
        reference = decoder.double()(inputs.double()).numpy()
    fist_actions = fist.SkillNetworks(model_path).decode(states, z)
    return (float(np.max(np.abs(pytorch_actions - fist_actions))), float(np.max(np.abs(reference))),
            float(np.max(np.abs(pytorch_actions - reference))))


def matches(difference, scale, tolerance=1e-5):
    """Whether a difference is within `tolerance` relative to the actions' scale (at least 1)."""
    return difference <= tolerance * max(1.0, scale)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="a skill model.pt")
    parser.add_argument("--rows", type=int, default=256, help="random (state, z) rows to compare")
    args = parser.parse_args()
    difference, scale, pytorch_rounding = compare(args.model, args.rows)
    print(f"largest |PyTorch - fist| over {args.rows} rows: {difference:.3g} (largest |action| {scale:.3g}; "
          f"PyTorch float32 against float64: {pytorch_rounding:.3g})")
    ok = matches(difference, scale)
    print("match: within 1e-5 of the actions' scale" if ok else "MISMATCH: beyond 1e-5 of the actions' scale")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
