"""Data-parallel training across processes (c10d, Gloo on loopback): N processes with batch B end
where one process with batch N * B does; a rank that dies stops the others with an error naming it;
a killed run resumes from rank 0's checkpoint in every rank."""
import json
import os
import pathlib
import signal
import socket
import subprocess
import time

import pytest

import torch  # Debian's python3-torch, which scripts/install-deps.sh installs

FIST = os.environ.get("FIST_EXECUTABLE", "")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_ranks(args, world=2, extra_env=None, port=None):
    port = port or free_port()
    procs = []
    for rank in range(world):
        env = dict(os.environ, RANK=str(rank), LOCAL_RANK=str(rank), WORLD_SIZE=str(world),
                   MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), **(extra_env or {}))
        procs.append(subprocess.Popen([FIST, *map(str, args)], env=env, stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True))
        procs[-1].master_port = port
    return procs


def finish(procs, timeout=120):
    outputs = [p.communicate(timeout=timeout) for p in procs]
    for rank, (p, (_, err)) in enumerate(zip(procs, outputs)):
        assert p.returncode == 0, f"rank {rank} failed:\n{err}"
    return outputs


def run_single(args):
    done = subprocess.run([FIST, *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


def weights(model_path):
    return torch.jit.load(str(model_path)).state_dict()


def assert_close(a, b, tolerance):
    assert sorted(a) == sorted(b)
    worst = max(float((a[k].double() - b[k].double()).abs().max()) for k in a if a[k].numel())
    assert worst <= tolerance, f"largest parameter difference {worst}"
    return worst


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    if not FIST:
        pytest.fail("set FIST_EXECUTABLE to the built fist executable (ctest sets it)")
    path = tmp_path_factory.mktemp("dp") / "data.h5"
    run_single(["maze", "data", "--out", path, "--layout", "large", "--transitions", 6000, "--quiet"])
    return path


def test_two_processes_of_512_end_where_one_of_1024_does(tmp_path, data):
    common = ["train", "skills", "--data", data, "--steps", 6, "--quiet"]
    run_single(common + ["--batch", 1024, "--out", tmp_path / "one"])
    finish(start_ranks(common + ["--batch", 512, "--out", tmp_path / "two"]))
    assert_close(weights(tmp_path / "one" / "model.pt"), weights(tmp_path / "two" / "model.pt"), 1e-4)
    config = json.loads((tmp_path / "two" / "config.json").read_text())
    assert config["inputs"]["world_size"] == 2 and config["batch_size"] == 512
    # The logged losses are the global batch's.
    one = json.loads((tmp_path / "one" / "log.jsonl").read_text().splitlines()[-1])
    two = json.loads((tmp_path / "two" / "log.jsonl").read_text().splitlines()[-1])
    assert two["total"] == pytest.approx(one["total"], rel=1e-4)


def test_local_batch_norm_is_a_setting_recorded_with_the_run(tmp_path, data):
    common = ["train", "skills", "--data", data, "--steps", 4, "--quiet"]
    run_single(common + ["--batch", 1024, "--out", tmp_path / "one"])
    finish(start_ranks(common + ["--batch", 512, "--out", tmp_path / "local"],
                       extra_env={"FIST_DIST_BATCHNORM": "local"}))
    assert json.loads((tmp_path / "local" / "config.json").read_text())["inputs"]["batchnorm"] == "local"
    one, local = weights(tmp_path / "one" / "model.pt"), weights(tmp_path / "local" / "model.pt")
    # Each process normalises its own 512 rows: close to, but not, the 1024-row model.
    assert max(float((one[k].double() - local[k].double()).abs().max()) for k in one if one[k].numel()) > 1e-4


def test_the_distance_trains_alike_across_processes(tmp_path, data):
    common = ["train", "distance", "--data", data, "--steps", 8, "--quiet"]
    run_single(common + ["--batch", 256, "--out", tmp_path / "one"])
    finish(start_ranks(common + ["--batch", 128, "--out", tmp_path / "two"]))
    assert_close(weights(tmp_path / "one" / "model.pt"), weights(tmp_path / "two" / "model.pt"), 1e-4)


def wait_for(path, timeout):
    deadline = time.time() + timeout
    while time.time() < deadline and not path.exists():
        time.sleep(0.05)
    assert path.exists(), f"{path} did not appear within {timeout} s"


def test_a_killed_rank_stops_the_other_naming_it_and_the_run_resumes(tmp_path, data):
    args = ["train", "skills", "--data", data, "--steps", 40, "--batch", 256, "--checkpoint-every", 5,
            "--quiet", "--out", tmp_path / "run"]
    procs = start_ranks(args)
    wait_for(tmp_path / "run" / "checkpoint.pt", 60)
    procs[1].send_signal(signal.SIGKILL)
    started = time.time()
    _, err = procs[0].communicate(timeout=60)
    procs[1].communicate()
    assert procs[0].returncode != 0, "rank 0 went on without rank 1"
    assert time.time() - started < 60
    assert "rank 1 of 2 stopped answering" in err, err
    assert not (tmp_path / "run" / "model.pt").exists()
    # Both ranks resume from rank 0's last checkpoint and end where an uninterrupted run does.
    finish(start_ranks(args))
    finish(start_ranks(args[:-1] + [tmp_path / "whole"]))
    assert_close(weights(tmp_path / "run" / "model.pt"), weights(tmp_path / "whole" / "model.pt"), 0.0)


def listening_addresses(pid):
    """The local (address, port) of every TCP socket process `pid` listens on, from /proc."""
    inodes = set()
    for fd in pathlib.Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = []
    for table in ("tcp", "tcp6"):
        for line in pathlib.Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                address, port = fields[1].split(":")
                found.append((address, int(port, 16)))
    return found


LOOPBACK = {"0100007F",  # 127.0.0.1 (little-endian hex, as /proc/net/tcp writes it)
            "00000000000000000000000001000000",  # ::1
            "0000000000000000FFFF00000100007F"}  # ::ffff:127.0.0.1


def test_a_one_host_run_listens_on_loopback_only(tmp_path, data):
    procs = start_ranks(["train", "skills", "--data", data, "--steps", 300, "--batch", 64, "--checkpoint-every", 1000,
                         "--quiet", "--out", tmp_path / "run"])
    # Every socket either rank listens on, read every few milliseconds while both run (before this
    # was mended, rank 0's TCP store listened on every interface for the whole run).
    seen, polls = [], 0
    while all(p.poll() is None for p in procs):
        try:
            for p in procs:
                seen += [(p.pid, *a) for a in listening_addresses(p.pid)]
            polls += 1
        except (FileNotFoundError, ProcessLookupError):
            pass
        time.sleep(0.005)
    finish(procs)
    assert polls >= 20, f"the run ended after {polls} looks at its sockets; too short to tell"
    outside = [s for s in seen if s[1] not in LOOPBACK]
    assert not outside, f"sockets reachable from other hosts: {outside}"
    assert all(s[2] != procs[0].master_port for s in seen), "the rendezvous listens on MASTER_PORT"
    assert (tmp_path / "run" / "model.pt").is_file()


def test_a_second_run_on_the_port_of_a_live_one_is_refused_and_the_first_goes_on(tmp_path, data):
    first = start_ranks(["train", "skills", "--data", data, "--steps", 200, "--batch", 64, "--quiet", "--out",
                         tmp_path / "first"])
    wait_for(tmp_path / "first" / "config.json", 60)  # rank 0 has met the others
    second = start_ranks(["train", "skills", "--data", data, "--steps", 2, "--batch", 64, "--quiet", "--out",
                          tmp_path / "second"], port=first[0].master_port)
    for p in second:
        _, err = p.communicate(timeout=120)
        assert p.returncode != 0
        assert f"another run on this host uses MASTER_PORT {first[0].master_port}" in err, err
    finish(first)
    assert (tmp_path / "first" / "model.pt").is_file() and not (tmp_path / "second" / "model.pt").exists()


def test_a_slurm_steps_variables_stand_in_for_rank_and_world_size(tmp_path, data):
    port = free_port()
    procs = []
    for rank in range(2):
        env = {k: v for k, v in os.environ.items() if k not in ("RANK", "WORLD_SIZE", "LOCAL_RANK")}
        env.update(SLURM_PROCID=str(rank), SLURM_NTASKS="2", SLURM_LOCALID=str(rank), MASTER_ADDR="127.0.0.1",
                   MASTER_PORT=str(port))
        procs.append(subprocess.Popen([FIST, "train", "skills", "--data", str(data), "--steps", "2", "--batch", "64",
                                       "--quiet", "--out", str(tmp_path / "slurm")], env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    finish(procs)
    assert json.loads((tmp_path / "slurm" / "config.json").read_text())["inputs"]["world_size"] == 2


def test_without_the_variables_training_is_one_process(tmp_path, data):
    env = {k: v for k, v in os.environ.items() if k not in ("RANK", "WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT")}
    done = subprocess.run([FIST, "train", "skills", "--data", str(data), "--steps", "2", "--batch", "64", "--quiet",
                           "--out", str(tmp_path / "a")], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "world_size" not in json.loads((tmp_path / "a" / "config.json").read_text())["inputs"]


def test_a_malformed_variable_is_named(tmp_path, data):
    env = dict(os.environ, WORLD_SIZE="2", RANK="two", MASTER_ADDR="127.0.0.1", MASTER_PORT="1")
    done = subprocess.run([FIST, "train", "skills", "--data", str(data), "--steps", "2", "--out", str(tmp_path / "a")],
                          env=env, capture_output=True, text=True)
    assert done.returncode != 0 and "RANK='two' is not an integer" in done.stderr
    env.update(RANK="0", FIST_DIST_BATCHNORM="sync")
    done = subprocess.run([FIST, "train", "skills", "--data", str(data), "--steps", "2", "--out", str(tmp_path / "b")],
                          env=env, capture_output=True, text=True)
    assert done.returncode != 0 and "FIST_DIST_BATCHNORM='sync' (expected global or local)" in done.stderr


def test_the_reproduction_refuses_to_run_in_several_processes(tmp_path):
    env = dict(os.environ, WORLD_SIZE="2", RANK="1", MASTER_ADDR="127.0.0.1", MASTER_PORT=str(free_port()))
    done = subprocess.run([FIST, "reproduce", "pointmaze", "--budget", "smoke", "--work-dir", str(tmp_path)], env=env,
                          capture_output=True, text=True)
    assert done.returncode != 0 and "fist reproduce runs as one process" in done.stderr
    assert not list(tmp_path.iterdir())
