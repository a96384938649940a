"""The command line as a user meets it: exit codes, --help, --version, --quiet, and mistakes refused
before any work with a message naming the option and the value."""
import re
import subprocess

import pytest


@pytest.fixture(scope="module")
def fist_run(fist_executable):
    def run(*args):
        return subprocess.run([fist_executable, *map(str, args)], capture_output=True, text=True)
    return run


def command_lines(fist_run, words=()):
    """Every command line `fist --help` leads to, following each command listing down to its leaves."""
    listing = fist_run(*words, "--help").stdout
    if not listing.startswith(f"usage: {' '.join(('fist', *words))} <command>"):
        return [list(words)]
    names = re.findall(r"^  (\S+) ", listing.split("commands:\n", 1)[1].split("\n\n", 1)[0], re.M)
    assert names, listing
    found = []
    for name in names:
        found += command_lines(fist_run, (*words, name))
    return found


def test_every_help_names_the_value_each_option_expects(fist_run):
    lines = command_lines(fist_run)
    assert ["evaluate", "pointmaze"] in lines and ["kitchen", "expert"] in lines and len(lines) > 20
    for words in lines:
        if words == ["version"]:
            continue
        done = fist_run(*words, "--help")
        assert done.returncode == 0, (words, done.stderr)
        assert " VALUE" not in done.stdout, (words, done.stdout)
        options = re.findall(r"^  --(\S+)( \S+)?", done.stdout, re.M)
        assert options, (words, done.stdout)


def test_every_long_command_takes_quiet(fist_run):
    for words in (["maze", "data"], ["antmaze", "controller"], ["antmaze", "data"], ["kitchen", "expert"],
                  ["kitchen", "data"], ["train", "skills"], ["train", "distance"], ["finetune"],
                  ["evaluate", "pointmaze"], ["evaluate", "antmaze"], ["evaluate", "kitchen"],
                  ["reproduce", "pointmaze"], ["reproduce", "antmaze"], ["reproduce", "kitchen"]):
        assert "\n  --quiet\n" in fist_run(*words, "--help").stdout, words


def test_version(fist_run):
    for flag in ("--version", "version"):
        done = fist_run(flag)
        # The release, and the source's git version when built from a checkout; the build, its BLAS
        # and the CPU.
        assert done.returncode == 0 and re.fullmatch(
            r"fist \d+\.\d+\.\d+(\+[0-9a-f]+(-dirty)?)?\nbuild type: \w+\nBLAS: \S.*\nCPU: \S.*\n"
            r"kernel settings: \S.*\n", done.stdout), done.stdout


def test_reproduce_help_groups_the_methods_by_origin(fist_run):
    listed = " ".join(fist_run("reproduce", "pointmaze", "--help").stdout.split())
    assert re.search(r"the paper's: fist, spirl, bc, goal-bc, .*fist-oracle, fist-noisy-data; the authors' code: "
                     r"spirl-prior-ft; beyond the paper: fist-anywhere, fist-mean-z", listed), listed


def test_usage_errors_exit_2_and_runtime_errors_1(fist_run, tmp_path):
    for args in (["train", "skills", "--bogus", 1], ["nosuch"], ["train", "skills", "--data"],
                 ["evaluate", "pointmaze", "--out", tmp_path], ["evaluate", "pointmaze", "--demos"],
                 ["reproduce", "pointmaze", "--methods", "nosuch"], ["report", "kitchen", "--tasks", "9"]):
        done = fist_run(*args)
        assert done.returncode == 2, (args, done.returncode, done.stderr)
        assert done.stderr.startswith("fist: error: "), done.stderr
    done = fist_run("dataset", "info", tmp_path / "missing.h5")
    assert done.returncode == 1 and "missing.h5" in done.stderr, done.stderr


def test_policy_flags_that_contradict_each_other_are_named_as_flags(fist_run, tmp_path, pointmaze):
    base = ["evaluate", "pointmaze", "--skills", pointmaze["skills"], "--demos", pointmaze["demos"], "--out", tmp_path]
    for extra, message in ((["--lookup", "learned"], "--lookup learned needs --distance-model"),
                           (["--lookup-dims", 2, "--distance-model", pointmaze["distance"]],
                            "--lookup-dims needs --lookup euclidean"),
                           (["--lookup", "euclidean", "--plan-data", pointmaze["data"], "--z-from", "prior"],
                            "--plan-data needs --z-from inverse"),
                           (["--lookup", "euclidean", "--plan-data", pointmaze["data"], "--plan-dims", 2,
                             "--plan-distance", "learned", "--distance-model", pointmaze["distance"]],
                            "--plan-dims needs --plan-distance euclidean")):
        done = fist_run(*base, *extra)
        assert done.returncode == 2 and message in done.stderr, (extra, done.stderr)
        assert "key '" not in done.stderr, done.stderr


def test_an_unwritable_out_is_refused_before_the_evaluation(fist_run, pointmaze):
    done = fist_run("evaluate", "pointmaze", "--oracle", "--demos", pointmaze["demos"], "--out", "/proc/fist-out",
                    "--starts", 1, "--runs", 1)
    assert done.returncode == 1 and "--out /proc/fist-out" in done.stderr, done.stderr
    assert "episodes" not in done.stderr  # no evaluation ran (its progress line counts episodes)


def test_a_target_outside_the_maze_or_in_a_wall_is_refused(fist_run, tmp_path, pointmaze):
    for target, expected in (("100,100", "lies outside the maze"), ("0,0", "lies in a wall"), ("-3,2", "outside"),
                             ("nan,2", "outside")):
        done = fist_run("maze", "demos", "--target", target, "--out", tmp_path / "demos.h5")
        assert done.returncode == 2 and f"--target ({target.replace(',', ', ')})" in done.stderr, done.stderr
        assert expected in done.stderr, done.stderr
        done = fist_run("evaluate", "pointmaze", "--oracle", "--target", target, "--demos", pointmaze["demos"],
                        "--out", tmp_path, "--starts", 1, "--runs", 1, "--quiet")
        assert done.returncode == 2 and expected in done.stderr, done.stderr
    assert not (tmp_path / "demos.h5").exists()


def test_kitchen_commands_take_a_task_by_number_or_name(fist_run, tmp_path):
    # Read from the work directory as task1, whichever way it was named.
    for name in ("1", "task1"):
        done = fist_run("report", "kitchen", "--tasks", name, "--work-dir", tmp_path)
        assert done.returncode == 1 and "task1" in done.stderr and "result.json" in done.stderr, done.stderr


def test_the_kitchen_model_option_is_named_in_its_error(fist_run, tmp_path):
    for command in (["kitchen", "expert", "--episodes", 1], ["kitchen", "data", "--out", tmp_path / "data"]):
        done = fist_run(*command, "--model", tmp_path / "nowhere", "--quiet")
        assert done.returncode == 1, done.stderr
        assert f"--model {tmp_path / 'nowhere'}" in done.stderr and "FIST_KITCHEN_MODEL_DIR" not in done.stderr


def test_the_methods_page_is_what_the_registry_says(fist_run):
    from conftest import SOURCE_DIR
    done = fist_run("methods", "--markdown")
    assert done.returncode == 0, done.stderr
    page = (SOURCE_DIR / "docs" / "methods.md").read_text()
    assert done.stdout == page, "docs/methods.md is stale: regenerate it with `fist methods --markdown > docs/methods.md`"
    # Every method of every task is on it, with its origin.
    listing = fist_run("methods").stdout
    assert "fist-anywhere" in listing and "beyond the paper" in listing and "the authors' code" in listing


PINNED = "OPENBLAS_CORETYPE=Haswell ATEN_CPU_CAPABILITY=avx2 OPENBLAS_NUM_THREADS=1"


def test_portable_kernels_restart_fist_with_the_pinned_kernels_and_are_recorded(fist_executable, tmp_path):
    """`fist reproduce --portable-kernels`, started without the settings, restarts itself with them:
    OpenBLAS runs its Haswell kernels and result.json records the settings. Without the flag the
    environment's own settings (here none) are recorded."""
    import json
    import os
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "ATEN_CPU_CAPABILITY",
                                                           "OPENBLAS_NUM_THREADS")}
    common = ["reproduce", "pointmaze", "--budget", "smoke", "--methods", "fist", "--seeds", "1", "--quiet"]
    done = subprocess.run([fist_executable, *common, "--work-dir", tmp_path / "pinned", "--portable-kernels"],
                          capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    code = json.loads((tmp_path / "pinned" / "smoke" / "left" / "result.json").read_text())["code"]
    assert code["kernels"] == PINNED
    assert code["blas"].endswith("kernel Haswell)"), code["blas"]
    assert re.search(r"numbers digest of \S+/result.json: [0-9a-f]{16}\n", done.stdout), done.stdout
    done = subprocess.run([fist_executable, *common, "--work-dir", tmp_path / "own"], capture_output=True, text=True,
                          env=env)
    assert done.returncode == 0, done.stderr
    code = json.loads((tmp_path / "own" / "smoke" / "left" / "result.json").read_text())["code"]
    assert code["kernels"] == "none (the CPU's own choice)"
