"""Test helpers for the Zenoh tests: free loopback ports, polling, a ``reactask serve``
process. Only 127.0.0.1 is ever used."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from contextlib import contextmanager

import pytest

from reactask.deploy.client import RobotClient

DEADLINE = 30.0  # s: how long anything may take to happen on a loaded machine


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def eventually(check, what: str, deadline: float = DEADLINE, every: float = 0.02):
    """Poll ``check()`` until it returns something truthy (returned), or fail."""
    end = time.monotonic() + deadline
    while True:
        v = check()
        if v:
            return v
        if time.monotonic() > end:
            pytest.fail(f"never happened: {what}")
        time.sleep(every)


class Served:
    def __init__(self, proc: subprocess.Popen, port: int, cell: str) -> None:
        self.proc, self.port, self.cell = proc, port, cell
        self.final: dict | None = None


@contextmanager
def serve(task: str, cell: str, *extra: str, port: int | None = None):
    """``reactask serve`` in another process; yields once its status answers; on the way out
    stops it (SIGTERM) and keeps its final status (--json)."""
    port = port or free_port()
    proc = subprocess.Popen([sys.executable, "-m", "reactask.cli.main", "serve", task,
                             "--cell", cell, "--port", str(port), "--json", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    s = Served(proc, port, cell)
    try:
        with RobotClient(cell, port=port) as probe:
            try:
                probe.wait_for_node(DEADLINE)
            except TimeoutError:
                proc.kill()
                out, errs = proc.communicate()
                pytest.fail(f"reactask serve did not come up: {errs}")
        yield s
    finally:
        if proc.poll() is None:
            proc.terminate()
        out, errs = proc.communicate(timeout=DEADLINE)
        if out.strip():
            s.final = json.loads(out)
