"""Two commands asked for one training run train it once: the second waits for the first and finds
the run cached. It says it waits, unless told --quiet."""
import os
import subprocess
import time

FIST = os.environ.get("FIST_EXECUTABLE", "")


def test_a_waiting_run_says_so_unless_quiet(tmp_path):
    assert FIST, "set FIST_EXECUTABLE to the built fist executable (ctest sets it)"
    data = tmp_path / "data.h5"
    made = subprocess.run([FIST, "maze", "data", "--out", str(data), "--layout", "large", "--transitions", "4000", "--quiet"],
                          capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    train = [FIST, "train", "skills", "--data", str(data), "--out", str(tmp_path / "run"), "--batch", "64"]
    first = subprocess.Popen(train + ["--steps", "1000", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while not (tmp_path / "run" / "config.json").exists():  # written once it holds the run's lock
        assert first.poll() is None, first.communicate()
        time.sleep(0.05)
    quiet = subprocess.Popen(train + ["--steps", "1000", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    told = subprocess.Popen(train + ["--steps", "1000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = [p.communicate(timeout=600) + (p.returncode,) for p in (first, quiet, told)]
    assert all(code == 0 for _, _, code in results), results
    # Both found the run the first trained; only the one not told --quiet said it waited.
    assert "waiting for another process" not in results[1][1], results[1][1]
    assert "waiting for another process training" in results[2][1], results[2][1]
