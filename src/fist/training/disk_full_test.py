"""A checkpoint that cannot be written (the disk full, a file-size limit) is a clean error naming the
file: the previous checkpoint is kept as it was, no temporary is left behind (nor one that a killed
run left), and a rerun once there is room resumes to the model an uninterrupted run makes."""
import os
import resource
import signal
import subprocess
import time

import pytest

import torch  # Debian's python3-torch, which scripts/install-deps.sh installs

FIST = os.environ.get("FIST_EXECUTABLE", "")


def run(args, **kwargs):
    return subprocess.run([FIST, *map(str, args)], capture_output=True, text=True, **kwargs)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    if not FIST:
        pytest.fail("set FIST_EXECUTABLE to the built fist executable (ctest sets it)")
    path = tmp_path_factory.mktemp("disk_full") / "data.h5"
    done = run(["maze", "data", "--out", path, "--layout", "large", "--transitions", 6000, "--quiet"])
    assert done.returncode == 0, done.stderr
    return path


def file_size_limit(limit):
    """For preexec_fn: writes past `limit` bytes fail with EFBIG (SIGXFSZ ignored), as on a full disk."""
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def dead_pid():
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


def weights(path):
    return torch.jit.load(str(path)).state_dict()


def test_a_checkpoint_that_cannot_be_written_keeps_the_old_one_and_a_rerun_resumes(tmp_path, data):
    # Long enough that the run is killed at one of its first checkpoints with many still to write.
    args = ["train", "skills", "--data", data, "--steps", 300, "--batch", 64, "--checkpoint-every", 5, "--quiet"]
    whole = run(args + ["--out", tmp_path / "whole"])
    assert whole.returncode == 0, whole.stderr

    out = tmp_path / "run"
    killed = subprocess.Popen([FIST, *map(str, args + ["--out", out])], stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while not (out / "checkpoint.pt").exists() and time.time() < deadline:
        time.sleep(0.01)
    killed.send_signal(signal.SIGKILL)
    killed.wait()
    assert (out / "checkpoint.pt").exists() and not (out / "model.pt").exists()
    before = (out / "checkpoint.pt").read_bytes()
    # What a process killed mid-write leaves: its temporary.
    stale = out / f"checkpoint.pt.tmp.{dead_pid()}"
    stale.write_bytes(b"x" * 1000)

    full = run(args + ["--out", out], preexec_fn=file_size_limit(len(before) // 2))
    assert full.returncode == 1, full.stderr
    assert "checkpoint.pt" in full.stderr and "the file was left as it was" in full.stderr, full.stderr
    assert "internal error" not in full.stderr and "terminate" not in full.stderr
    assert (out / "checkpoint.pt").read_bytes() == before
    assert not list(out.glob("*.tmp.*")), list(out.glob("*.tmp.*"))

    resumed = run(args + ["--out", out])
    assert resumed.returncode == 0, resumed.stderr
    a, b = weights(tmp_path / "whole" / "model.pt"), weights(out / "model.pt")
    assert sorted(a) == sorted(b)
    assert all(torch.equal(a[k], b[k]) for k in a)
