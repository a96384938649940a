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


def test_evaluate_from_python_returns_what_eval_json_holds(tmp_path, pointmaze):
    r = fist.evaluate("pointmaze", oracle=True, demos=pointmaze["demos"], starts=2, runs=1, max_steps=20, out=tmp_path,
                      quiet=True)
    assert r == json.loads((tmp_path / "eval.json").read_text())
    assert r["episodes_total"] == 2 and len(r["episodes"]) == 2
    assert fist.evaluate("pointmaze", help=True) is None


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


@pytest.fixture(scope="module")
def smoke_reproduction(tmp_path_factory):
    """The smoke budget's Left comparison of FIST, BC+FT and FIST from anywhere, one seed, from Python."""
    work = tmp_path_factory.mktemp("reproduction")
    r = fist.reproduce(task="pointmaze", budget="smoke", methods="fist,bc,fist-anywhere", seeds=1, work_dir=work,
                       quiet=True)
    return r, work / "smoke" / "left"


def test_a_reproduction_from_python_returns_what_result_json_holds(smoke_reproduction, capfd):
    r, left = smoke_reproduction
    results = json.loads((left / "result.json").read_text())
    assert r == {"left": results}
    assert (results["task"], results["variant"], results["budget"]) == ("pointmaze", "left", "smoke")
    assert sorted(results["methods"]) == ["bc", "fist", "fist-anywhere"]
    # Every method's numbers name the code that made them: this build, as `fist version` says it.
    capfd.readouterr()
    fist.command("version")
    version = capfd.readouterr().out.split("\n")[0].split(" ")[1]
    assert results["code"]["version"] == version
    assert {m["code_version"] for m in results["methods"].values()} == {version}
    assert {name: m["origin"] for name, m in results["methods"].items()} == {
        "fist": "paper", "bc": "paper", "fist-anywhere": "beyond-the-paper"}
    (seed0,) = results["methods"]["fist"]["seeds"]
    assert seed0["seed"] == 0
    # Each protocol's summary is that of the episodes its evaluation wrote.
    for protocol, suffix in (("random", ""), ("replay", "_replay")):
        episodes = json.loads((left / "fist" / "seed0" / f"eval{suffix}.json").read_text())["episodes"]
        assert seed0[protocol]["episodes"] == len(episodes) > 0
        for metric in ("length", "success"):
            mean = sum(e["metrics"][metric] for e in episodes) / len(episodes)
            assert seed0[protocol][metric]["mean"] == pytest.approx(mean, abs=1e-9), (protocol, metric)


def test_evaluating_the_policy_a_reproduction_recorded_gives_its_episodes(smoke_reproduction, tmp_path):
    """`fist evaluate --policy` with the spec `fist reproduce` recorded for FIST from anywhere rebuilds the
    policy: the same episodes, step counts and final states to the bit, under the protocol's starts."""
    _, left = smoke_reproduction
    seed0 = left / "fist-anywhere" / "seed0"
    spec = json.loads((seed0 / "policy.json").read_text())
    assert spec["plan"]["data"].endswith("data.h5") and spec["skills"].endswith("model.pt")
    ran = json.loads((seed0 / "eval.json").read_text())
    config = ran["config"]
    again = fist.evaluate("pointmaze", policy=seed0 / "policy.json", starts=config["starts"], runs=config["runs"],
                          max_steps=config["max_steps"], seed=config["seed"], out=tmp_path, quiet=True)
    assert again["start_states"] == ran["start_states"]
    assert again["episodes"] == ran["episodes"]
    assert len({tuple(e["final_observation"]) for e in ran["episodes"]}) == len(ran["episodes"])  # not all alike
    # A skill policy's spec is recorded; BC+FT's policy is none.
    assert (left / "fist" / "seed0" / "policy.json").is_file()
    assert not (left / "bc" / "seed0" / "policy.json").exists()


def test_held_out_seeds_share_the_pretraining_and_keep_results_of_their_own(smoke_reproduction):
    """`--seed-set heldout` runs seeds 100, ... on the development run's data, demos and pretraining
    (cached, not retrained), with starts of its own, into <variant>/heldout; the development results
    stay as they were, and `fist report --seed-set heldout` reports the held-out ones."""
    _, left = smoke_reproduction
    work = left.parent.parent
    development = (left / "result.json").read_text()
    r = fist.reproduce(task="pointmaze", budget="smoke", methods="fist", seeds=2, seed_set="heldout", work_dir=work,
                       quiet=True)
    held = json.loads((left / "heldout" / "result.json").read_text())
    assert r == {"left": held}
    assert held["seed_set"] == "heldout" and held["seed"] == 0
    assert [s["seed"] for s in held["methods"]["fist"]["seeds"]] == [100, 101]
    cached = {s["stage"]: s["cached"] for s in held["stages"]}
    assert cached["skill pretraining"] and cached["distance pretraining"], cached
    assert not cached["skill fine-tuning"], cached
    assert (left / "result.json").read_text() == development
    assert "seed_set" not in json.loads(development)
    ran = json.loads((left / "heldout" / "fist" / "seed100" / "eval.json").read_text())
    dev = json.loads((left / "fist" / "seed0" / "eval.json").read_text())
    assert ran["start_states"] != dev["start_states"]
    fist.report(task="pointmaze", budget="smoke", seed_set="heldout", work_dir=work)
    page = (left.parent / "heldout" / "results.md").read_text()
    assert "Held-out seeds" in page and "--seed-set heldout" in page
    # The development seeds' numbers beside them: FIST ran on both.
    assert "Held-out seeds beside the development seeds" in page
    assert [line for line in page.splitlines() if line.startswith("| left | fist |")]
