"""The command line's training, fine-tuning, evaluation and reproduction as Python functions."""
import json

import pytest

import fist


def test_training_takes_the_command_lines_settings(tmp_path, pointmaze):
    settings = {"data": pointmaze["data"], "steps": 20, "batch": 32}
    assert fist.train_skills(settings, out=tmp_path / "a", quiet=True, seed=3) == 0
    config = json.loads((tmp_path / "a" / "config.json").read_text())
    assert config["steps"] == 20 and config["batch_size"] == 32 and config["seed"] == 3
    assert (tmp_path / "a" / "model.pt").is_file()


def test_finetuning_from_python(tmp_path, pointmaze):
    fist.finetune(from_=pointmaze["skills"], demos=pointmaze["demos"], out=tmp_path / "ft", steps=5, quiet=True)
    assert (tmp_path / "ft" / "model.pt").is_file()


def test_evaluate_from_python(tmp_path, pointmaze):
    fist.evaluate("pointmaze", oracle=True, demos=pointmaze["demos"], starts=2, runs=1, max_steps=20, out=tmp_path,
                  quiet=True)
    assert json.loads((tmp_path / "eval.json").read_text())["episodes_total"] == 2


def test_a_command_line_error_raises_with_its_message(tmp_path, pointmaze):
    with pytest.raises(fist.Error, match="--bogus"):
        fist.train_skills(data=pointmaze["data"], out=tmp_path / "x", bogus=1)
    with pytest.raises(fist.Error, match="unknown command 'fist nosuch'"):
        fist.command("nosuch")
    with pytest.raises(ValueError, match="settings: expected a dict"):
        fist.train_skills(["--data", "x"])


def test_any_command_line_runs(capfd):
    assert fist.command("version") == 0
    assert "fist 0.1.0" in capfd.readouterr().out


def test_a_reproduction_from_python(tmp_path):
    fist.reproduce("pointmaze", budget="smoke", methods=["fist"], seeds=1, work_dir=tmp_path, quiet=True)
    left = tmp_path / "smoke" / "left"
    results = json.loads((left / "result.json").read_text())
    assert (results["task"], results["variant"], results["budget"]) == ("pointmaze", "left", "smoke")
    assert list(results["methods"]) == ["fist"]
    (seed0,) = results["methods"]["fist"]["seeds"]
    assert seed0["seed"] == 0
    # Each protocol's summary is that of the episodes its evaluation wrote.
    for protocol, suffix in (("random", ""), ("replay", "_replay")):
        episodes = json.loads((left / "fist" / "seed0" / f"eval{suffix}.json").read_text())["episodes"]
        assert seed0[protocol]["episodes"] == len(episodes) > 0
        for metric in ("length", "success"):
            mean = sum(e["metrics"][metric] for e in episodes) / len(episodes)
            assert seed0[protocol][metric]["mean"] == pytest.approx(mean, abs=1e-9), (protocol, metric)
