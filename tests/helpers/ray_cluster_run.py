"""Test helper: a grid on a two-node Ray cluster on this machine, with one trial's worker killed mid-trial.

Run inside a fresh network namespace (``unshare -n``, loopback only), so every Ray process binds and talks
to 127.0.0.1 and nothing else: ``python tests/helpers/ray_cluster_run.py SPEC DATA OUT REPORT.json``. It starts
``ray start --head`` and a second ``ray start --address`` node with its own resources, waits for both,
runs the grid with ``--backend ray`` while a watcher SIGKILLs the first trial worker once its trial has
started, then stops the cluster. REPORT.json gets the killed pid and the grid's outcome.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

PORT = 6391
TRIAL_TITLE = b"ray::ImplicitFunc.train"  # the title of a Ray Tune function-trainable worker while it trains


def _ray(*args: str) -> None:
    subprocess.run(["ray", *args], check=True, capture_output=True, timeout=120)


def _listening(port: int) -> bool:
    """Whether something still accepts connections on 127.0.0.1:port (the head's GCS)."""
    with socket.socket() as sock:
        sock.settimeout(1.0)
        return sock.connect_ex(("127.0.0.1", port)) == 0


def _trial_workers() -> list[int]:
    pids = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                if (proc / "cmdline").read_bytes().startswith(TRIAL_TITLE):
                    pids.append(int(proc.name))
            except OSError:
                continue
    return pids


def _kill_first_trial(killed: list[int], stop: threading.Event) -> None:
    """SIGKILL the first trial worker as soon as it is training (mid-trial: its result is not reported yet)."""
    while not stop.is_set():
        workers = _trial_workers()
        if workers:
            os.kill(workers[0], signal.SIGKILL)
            killed.append(workers[0])
            return
        time.sleep(0.05)


def main() -> int:
    spec_path, data, out, report_path = sys.argv[1:]
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(16)  # Ray requires token authentication for a cluster
    os.environ["PYTHONPATH"] = str(Path(__file__).resolve().parents[2])
    sys.path.insert(0, os.environ["PYTHONPATH"])
    common = ("--node-ip-address=127.0.0.1", "--num-cpus=1", "--disable-usage-stats")
    killed: list[int] = []
    stop = threading.Event()
    report: dict = {}
    try:
        _ray("start", "--head", f"--port={PORT}", "--include-dashboard=false", '--resources={"head": 1}', *common)
        _ray("start", f"--address=127.0.0.1:{PORT}", '--resources={"second": 1}', *common)
        import ray

        ray.init(address=f"127.0.0.1:{PORT}", log_to_driver=False)
        deadline = time.monotonic() + 60
        while len([n for n in ray.nodes() if n["Alive"]]) < 2:
            if time.monotonic() > deadline:
                raise RuntimeError("the second node did not join within 60 s")
            time.sleep(0.2)
        report["nodes"] = sorted(n["NodeManagerAddress"] for n in ray.nodes() if n["Alive"])
        from experiments.grid.run import run_grid
        from experiments.grid.spec import load_grid_spec

        watcher = threading.Thread(target=_kill_first_trial, args=(killed, stop), daemon=True)
        watcher.start()
        t0 = time.perf_counter()
        outcome = run_grid(load_grid_spec(spec_path, data=data), out, backend="ray", workers=2,
                           address=f"127.0.0.1:{PORT}", log=lambda _: None)
        report.update(ran=outcome.ran, wall_s=time.perf_counter() - t0)
        ray.shutdown()
    finally:
        stop.set()
        report["killed"] = killed
        subprocess.run(["ray", "stop", "--force"], capture_output=True, timeout=120)
        report["stopped"] = not _listening(PORT)
        Path(report_path).write_text(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
