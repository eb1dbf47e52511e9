"""`flexbed campaign --backend ray --address` on a real two-node Ray cluster.

The cluster is started the way a user starts one: ``ray start --head`` and a second
``ray start --address=HEAD`` (two raylets on this machine, one CPU each), each in its own
temporary directory and on ports picked free, not Ray's defaults. The campaign runs in a
separate ``flexbed`` process that connects with ``--address``; its ``results.csv`` must equal
the local backend's byte for byte, and each node's worker logs must show that node ran samples.

Teardown never uses ``ray stop`` (it kills every Ray process of the user on the machine): each
``ray start --block`` is sent SIGTERM (it then stops the processes it started), and anything
still alive in the sessions this fixture created is killed by its process id.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("ray", reason="ray is not installed (pip install 'flexbed[ray]')")

pytestmark = pytest.mark.slow

SCENARIO = "vts.hyst_grav"
ARGV = ["campaign", SCENARIO, "--samples", "5", "--seed", "7", "--duration", "0.2"]
N_ROWS = 7  # 2 corners + 5 draws
START_TIMEOUT = 120.0
RUN_TIMEOUT = 300.0
ENV = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "PYTHONUNBUFFERED": "1"}
RAY_CLI = "import sys; from ray.scripts.scripts import main; sys.exit(main())"


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


@dataclass
class Node:
    proc: subprocess.Popen
    temp_dir: Path
    log: Path

    def run_sample_count(self) -> int:
        """Tasks this node's workers started (Ray writes ``:task_name:`` per task)."""
        sessions = [d for d in self.temp_dir.glob("session_*") if not d.is_symlink()]
        return sum(
            f.read_text(errors="replace").count(":task_name:run_sample")
            for d in sessions
            for f in d.glob("logs/worker-*.out")
        )


@dataclass
class Cluster:
    address: str
    nodes: list[Node]


def _ray_start(args: list[str], temp_dir: Path, log: Path) -> Node:
    temp_dir.mkdir()
    cmd = [sys.executable, "-c", RAY_CLI, "start", "--block", "--num-cpus", "1"]
    cmd += ["--node-ip-address", "127.0.0.1", "--temp-dir", str(temp_dir)]
    cmd += ["--object-store-memory", str(80 * 2**20), "--disable-usage-stats", *args]
    with log.open("wb") as f:
        proc = subprocess.Popen(
            cmd, stdout=f, stderr=subprocess.STDOUT, env=ENV, start_new_session=True
        )
    return Node(proc, temp_dir, log)


def _wait_started(node: Node, deadline: float) -> None:
    while time.monotonic() < deadline:
        if "Ray runtime started" in node.log.read_text(errors="replace"):
            return
        if node.proc.poll() is not None:
            pytest.fail(f"ray start exited {node.proc.returncode}:\n{node.log.read_text()}")
        time.sleep(0.2)
    pytest.fail(f"ray start did not come up in {START_TIMEOUT} s:\n{node.log.read_text()}")


def _wait_for_nodes(address: str, n: int, timeout: float) -> None:
    """Block until the cluster reports ``n`` alive nodes and ``n`` CPUs (a separate driver)."""
    probe = (
        "import sys, time, ray\n"
        f"ray.init(address={address!r}, include_dashboard=False, log_to_driver=False)\n"
        f"end = time.monotonic() + {timeout}\n"
        "while time.monotonic() < end:\n"
        "    alive = [x for x in ray.nodes() if x['Alive']]\n"
        f"    if len(alive) == {n} and ray.cluster_resources().get('CPU') == {n}:\n"
        "        sys.exit(0)\n"
        "    time.sleep(0.2)\n"
        "sys.exit(f'cluster has {len(alive)} nodes, {ray.cluster_resources()}')\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], env=ENV, capture_output=True, text=True,
        timeout=timeout + 60,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]


def _pids_in_sessions(sids: set[int]) -> list[int]:
    """Live processes whose session id is one of ``sids`` (read from /proc; none without it)."""
    out: list[int] = []
    proc = Path("/proc")
    for entry in proc.iterdir() if proc.is_dir() else ():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if int(fields[3]) in sids and fields[0] != "Z":  # fields[3]: session id
            out.append(int(entry.name))
    return out


def _stop(nodes: list[Node]) -> None:
    sids = {n.proc.pid for n in nodes}  # each `ray start` leads its own session
    for n in reversed(nodes):  # the added node first, then the head
        if n.proc.poll() is None:
            n.proc.send_signal(signal.SIGTERM)
    for n in reversed(nodes):
        try:
            n.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(n.proc.pid, signal.SIGKILL)
            n.proc.wait(timeout=10)
    deadline = time.monotonic() + 15
    while (left := _pids_in_sessions(sids)) and time.monotonic() < deadline:
        time.sleep(0.2)
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.fixture(scope="module")
def ray_cluster() -> Iterator[Cluster]:
    """A head node plus one more node, one CPU each, in a short temporary directory (Ray's
    Unix socket paths must stay under 108 characters)."""
    root = Path(tempfile.mkdtemp(prefix="fbray", dir="/tmp"))
    gcs, dash, agent_h, agent_w = _free_ports(4)
    address = f"127.0.0.1:{gcs}"
    nodes: list[Node] = []
    try:
        deadline = time.monotonic() + START_TIMEOUT
        head = ["--head", "--port", str(gcs), "--include-dashboard=false"]
        head += ["--dashboard-port", str(dash), "--dashboard-agent-listen-port", str(agent_h)]
        nodes.append(_ray_start(head, root / "head", root / "head.log"))
        _wait_started(nodes[0], deadline)
        worker = ["--address", address, "--dashboard-agent-listen-port", str(agent_w)]
        nodes.append(_ray_start(worker, root / "node2", root / "node2.log"))
        _wait_started(nodes[1], deadline)
        _wait_for_nodes(address, 2, max(10.0, deadline - time.monotonic()))
        yield Cluster(address, nodes)
    finally:
        _stop(nodes)
        shutil.rmtree(root, ignore_errors=True)


def _flexbed(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "flexbed.cli", *args],
        env=ENV, capture_output=True, text=True, timeout=RUN_TIMEOUT,
    )  # fmt: skip


@pytest.fixture(scope="module")
def local_table(tmp_path_factory) -> bytes:
    """results.csv of the same campaign on the local backend, one worker."""
    out = tmp_path_factory.mktemp("local")
    local = _flexbed(*ARGV, "--workers", "1", "--out", str(out))
    assert local.returncode == 0, local.stderr
    return (out / "results.csv").read_bytes()


def test_campaign_on_a_two_node_cluster_equals_the_local_table(ray_cluster, local_table, tmp_path):
    t0 = time.monotonic()
    ray = _flexbed(
        *ARGV, "--backend", "ray", "--address", ray_cluster.address, "--out", str(tmp_path / "ray")
    )
    wall = time.monotonic() - t0
    assert ray.returncode == 0, ray.stderr
    assert f"{N_ROWS} ok" in ray.stdout, ray.stdout
    got = (tmp_path / "ray" / "results.csv").read_bytes()
    assert got == local_table
    assert got.count(b"\n") == N_ROWS + 1
    deadline = time.monotonic() + 10  # worker stdout reaches its log file asynchronously
    while True:
        counts = [n.run_sample_count() for n in ray_cluster.nodes]
        if sum(counts) == N_ROWS or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    digest = hashlib.sha256(got).hexdigest()[:16]
    print(f"ray campaign {wall:.1f} s, samples per node {counts}, results.csv sha256 {digest}")
    assert sum(counts) == N_ROWS and all(c > 0 for c in counts), counts


def test_runtime_env_working_dir_reaches_every_node(ray_cluster, local_table, tmp_path):
    """``--runtime-env '{"working_dir": D}'``: Ray ships D to each node that runs samples."""
    marker = "flexbed-runtime-env-marker.txt"
    wd = tmp_path / "wd"
    wd.mkdir()
    (wd / marker).write_text("shipped by ray\n")
    env = json.dumps({"working_dir": str(wd)})
    out = tmp_path / "ray"
    done = _flexbed(
        *ARGV, "--backend", "ray", "--address", ray_cluster.address, "--runtime-env", env,
        "--out", str(out),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert (out / "results.csv").read_bytes() == local_table
    for node in ray_cluster.nodes:
        shipped = [
            p
            for d in node.temp_dir.glob("session_*")
            if not d.is_symlink()
            for p in d.glob(f"runtime_resources/working_dir_files/*/{marker}")
        ]
        assert shipped, f"working_dir not unpacked on {node.temp_dir.name}"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--backend", "ray", "--runtime-env", "{bad"], "--runtime-env is not valid JSON"),
        (["--backend", "ray", "--runtime-env", "[1]"], "--runtime-env must be a JSON object"),
        (["--runtime-env", "{}"], "--runtime-env needs --backend ray"),
    ],
)
def test_bad_runtime_env_exits_2_with_one_line(args, needle, tmp_path):
    done = _flexbed(*ARGV, *args, "--out", str(tmp_path))
    err = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(err) == 1 and needle in err[0], done.stderr


def test_an_address_with_nothing_listening_fails_in_one_line(tmp_path):
    (port,) = _free_ports(1)
    done = _flexbed(
        *ARGV, "--backend", "ray", "--address", f"127.0.0.1:{port}", "--out", str(tmp_path)
    )
    assert done.returncode == 2
    err = done.stderr.strip().splitlines()
    assert len(err) == 1 and f"cannot connect to Ray at 127.0.0.1:{port}" in err[0], err
