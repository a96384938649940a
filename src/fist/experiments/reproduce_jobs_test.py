"""`fist reproduce --jobs`: seeds run in worker processes give the results of one process to the
bit, and a worker that fails stops the run with an error naming its seed and its log."""
import json
import os
import pathlib
import re
import subprocess

import pytest

FIST = os.environ.get("FIST_EXECUTABLE", "")
RUN = ["reproduce", "pointmaze", "--region", "left", "--budget", "smoke", "--methods", "fist,bc", "--seeds", "3",
       "--quiet"]


def reproduce(work_dir, *extra):
    if not FIST:
        pytest.fail("set FIST_EXECUTABLE to the built fist executable (ctest sets it)")
    return subprocess.run([FIST, *RUN, "--work-dir", str(work_dir), *extra], capture_output=True, text=True,
                          timeout=600)


def results_of(work_dir):
    return pathlib.Path(work_dir) / "smoke" / "left"


def test_two_jobs_give_the_results_of_one_process(tmp_path):
    one = reproduce(tmp_path / "one")
    assert one.returncode == 0, one.stderr
    two = reproduce(tmp_path / "two", "--jobs", "2")
    assert two.returncode == 0, two.stderr
    a = json.loads((results_of(tmp_path / "one") / "result.json").read_text())
    b = json.loads((results_of(tmp_path / "two") / "result.json").read_text())
    for name in ("fist", "bc"):
        assert [s["seed"] for s in b["methods"][name]["seeds"]] == [0, 1, 2]
        assert b["methods"][name]["seeds"] == a["methods"][name]["seeds"]
        assert b["methods"][name]["across_seeds"] == a["methods"][name]["across_seeds"]
    for table in ("per_start.csv", "per_start_replay.csv"):
        assert (results_of(tmp_path / "two") / table).read_text() == (results_of(tmp_path / "one") / table).read_text()
    # Seed 1 ran in the worker: its evaluation files are there, its hand-over file is gone.
    assert (results_of(tmp_path / "two") / "fist" / "seed1" / "eval.json").exists()
    assert len(list(results_of(tmp_path / "two").glob("worker1.*.log"))) == 1
    assert not list(results_of(tmp_path / "two").glob("worker1.*.json"))
    # Each process began with another shared stage: the worker trained the distance while the first
    # process trained the skills (the worker's stages follow the first process's in the list).
    stages = [s["stage"] for s in b["stages"]]
    begins = [i + 1 for i, s in enumerate(stages) if s == "demos"]
    assert len(begins) == 2, stages
    assert stages[begins[0]] == "skill pretraining", stages
    assert stages[begins[1]] == "distance pretraining", stages
    # The worker ran the experiment the first process wrote down (a file gone when it is done), which
    # result.json embeds.
    assert not list(results_of(tmp_path / "two").glob("experiment.*.json"))
    experiment = b["experiment"]
    assert (experiment["methods"], experiment["seeds"], experiment["jobs"]) == (["fist", "bc"], 3, 2)
    assert experiment["budget"]["name"] == "smoke" and experiment["variant"] == "left"


def test_an_experiment_file_reruns_the_experiment_and_takes_no_flag_it_sets(tmp_path):
    first = reproduce(tmp_path / "one", "--seeds", "1")
    assert first.returncode == 0, first.stderr
    result = results_of(tmp_path / "one") / "result.json"
    before = json.loads(result.read_text())
    # From the result.json: every stage cached, the same numbers.
    again = subprocess.run([FIST, "reproduce", "pointmaze", "--experiment", str(result)], capture_output=True,
                           text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    after = json.loads(result.read_text())
    trained = [s for s in after["stages"] if not s["stage"].startswith("evaluation")]
    assert len(trained) >= 6 and all(s["cached"] for s in trained), trained
    assert after["methods"]["fist"]["seeds"] == before["methods"]["fist"]["seeds"]
    # A flag that the file sets is refused, naming it.
    mixed = subprocess.run([FIST, "reproduce", "pointmaze", "--experiment", str(result), "--seeds", "2"],
                           capture_output=True, text=True, timeout=60)
    assert mixed.returncode == 2 and "--seeds beside --experiment" in mixed.stderr, mixed.stderr


def test_a_failed_worker_stops_the_run_naming_its_seed_and_log(tmp_path):
    # Seed 1's output folder is a file, so the worker that runs it fails.
    blocked = results_of(tmp_path) / "fist" / "seed1"
    blocked.parent.mkdir(parents=True)
    blocked.write_text("not a folder")
    done = reproduce(tmp_path, "--jobs", "2")
    assert done.returncode != 0
    assert "worker process for seed 1 failed" in done.stderr
    assert re.search(r"worker1\.\d+\.log", done.stderr), done.stderr
    # The failed run leaves its log for the user, not the experiment file it handed the worker.
    assert not list(results_of(tmp_path).glob("experiment.*.json"))


def test_a_worker_seed_outside_the_run_is_an_error(tmp_path):
    done = reproduce(tmp_path, "--worker-seeds", "7", "--worker-result", str(tmp_path / "w.json"))
    assert done.returncode != 0
    assert "worker seed 7 is not one of the run's seeds (0,1,2)" in done.stderr


def test_two_commands_on_one_work_directory_keep_every_methods_results(tmp_path):
    # Two users (or two shells) run different methods into one work directory at once, each with
    # its own worker: the shared stages are trained once and result.json ends with both methods.
    base = [FIST, "reproduce", "pointmaze", "--region", "left", "--budget", "smoke", "--seeds", "2", "--jobs", "2",
            "--quiet", "--work-dir", str(tmp_path)]
    runs = [subprocess.Popen(base + ["--methods", m], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for m in ("fist", "bc")]
    for run in runs:
        _, err = run.communicate(timeout=600)
        assert run.returncode == 0, err
    result = json.loads((results_of(tmp_path) / "result.json").read_text())
    assert sorted(result["methods"]) == ["bc", "fist"]
    for name in ("fist", "bc"):
        assert [s["seed"] for s in result["methods"][name]["seeds"]] == [0, 1]
