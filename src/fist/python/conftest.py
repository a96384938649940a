"""Shared fixtures of the Python tests: the `fist` executable, and tiny PointMaze data, demos and
models made once per session (seconds)."""
import os
import pathlib
import shutil
import subprocess

import pytest

import fist

SOURCE_DIR = pathlib.Path(os.environ.get("FIST_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[3]))

# The Kitchen model, as the C++ tests find it: FIST_KITCHEN_MODEL_DIR, else the shared copy beside
# the repository.
if not os.environ.get("FIST_KITCHEN_MODEL_DIR"):
    shared = SOURCE_DIR.parent / "shared" / "assets" / "d4rl_kitchen"
    if (shared / "adept_envs" / "franka" / "assets" / "franka_kitchen_jntpos_act_ab.xml").is_file():
        os.environ["FIST_KITCHEN_MODEL_DIR"] = str(shared)


@pytest.fixture(scope="session")
def fist_executable():
    path = os.environ.get("FIST_EXECUTABLE") or shutil.which("fist")
    if not path:
        pytest.fail("set FIST_EXECUTABLE to the built fist executable (ctest sets it)")
    return path


@pytest.fixture(scope="session")
def run_fist(fist_executable):
    def run(*args):
        done = subprocess.run([fist_executable, *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, f"fist {' '.join(map(str, args))} failed:\n{done.stderr}"
        return done.stdout
    return run


@pytest.fixture(scope="session")
def pointmaze(tmp_path_factory, run_fist):
    """Paths of tiny PointMaze offline data, 3 Left demos, a skill model and a distance model."""
    d = tmp_path_factory.mktemp("pointmaze")
    paths = {
        "data": d / "data.h5",
        "demos": d / "demos.h5",
        "skills": d / "skills" / "model.pt",
        "distance": d / "distance" / "model.pt",
    }
    run_fist("maze", "data", "--out", paths["data"], "--layout", "large", "--transitions", 4000, "--quiet")
    run_fist("maze", "demos", "--out", paths["demos"], "--region", "left", "--count", 3)
    fist.train_skills(data=paths["data"], out=d / "skills", steps=30, batch=64, quiet=True)
    fist.train_distance(data=paths["data"], out=d / "distance", steps=30, batch=64, quiet=True)
    return paths
