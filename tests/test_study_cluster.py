"""A sweep on a cluster started with Dask's own commands, one of whose workers dies mid-study."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
from distributed import Client

from swarmsim.study import load_study

DASK = str(Path(sys.executable).parent / "dask")
STUDY = """
[study]
name = "cluster"
seeds = 8
[[study.scenarios]]
kind = "random_holes"
holes = 8
side = 40.0
count = 10
[study.planners.greedy]
[study.planners.cfa]
spanner = ["vrw", "theta6"]
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(procs: list[subprocess.Popen[bytes]]) -> None:
    """End the processes this test started (and only those), politely first."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def test_killed_worker_costs_a_retry_not_a_row(tmp_path: Path) -> None:
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    out = tmp_path / "out"
    address = f"tcp://127.0.0.1:{_free_port()}"
    logs = open(tmp_path / "dask.log", "wb")
    env = {**os.environ, "SWARMSIM_SCHEDULER": ""}
    procs: list[subprocess.Popen[bytes]] = []
    try:
        procs.append(
            subprocess.Popen(
                [DASK, "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                 "--no-dashboard"],
                stdout=logs, stderr=subprocess.STDOUT, env=env,
            )
        )  # fmt: skip
        # No nanny: the worker is the process we start, so killing it kills the worker.
        workers = [
            subprocess.Popen(
                [DASK, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                 "--name", f"w{i}"],
                stdout=logs, stderr=subprocess.STDOUT, env=env,
            )
            for i in range(2)
        ]  # fmt: skip
        procs += workers
        c = Client(address, timeout=120)
        c.wait_for_workers(2, timeout=180)
        names = {w["name"]: a for a, w in c.scheduler_info()["workers"].items()}
        sweep = subprocess.Popen(
            [sys.executable, "-m", "swarmsim", "sweep", str(study), "--out", str(out),
             "--scheduler", address],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
        )  # fmt: skip
        procs.append(sweep)
        deadline = time.monotonic() + 600
        # Kill w1 once rows are on disk and while it is running a batch.
        while sweep.poll() is None and not (
            any((out / "parts").glob("part-*.parquet")) and c.processing([names["w1"]])[names["w1"]]
        ):
            assert time.monotonic() < deadline, "no row written"
            time.sleep(0.05)
        assert sweep.poll() is None, "the sweep ended before a worker could be killed"
        rows_before = sum(len(pd.read_parquet(p)) for p in (out / "parts").glob("part-*.parquet"))
        workers[1].send_signal(signal.SIGKILL)
        workers[1].wait(timeout=30)
        c.close()
        stdout, stderr = sweep.communicate(timeout=900)
        assert sweep.returncode == 0, stderr.decode()
    finally:
        _stop(procs)
        logs.close()
    runs = list(load_study(study).runs())
    assert rows_before < len(runs)
    table = pd.read_parquet(out / "results.parquet")
    assert list(table["key"]) == [r.key for r in runs]  # every key, once, in grid order
    assert table["key"].is_unique
    assert (table["status"] == "ok").all(), list(table["message"])
    assert table["verified"].all()
    # The surviving worker finished what the killed one left.
    assert names["w0"] in set(table["worker"])
    assert b"24 runs (24 ok, 0 error, 0 timeout" in stdout
    assert not list((out / "parts").iterdir())
