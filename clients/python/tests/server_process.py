"""The real basintwin-server for the Python tests: started on a free loopback port (port 0,
read back from its log line ``serve: listening on 127.0.0.1:PORT``) with a temporary data
directory, stopped with SIGTERM (SIGKILL past a grace period) at the end. Also runs the
real ``basintwin`` CLI. Paths come from BASINTWIN_BIN_DIR (set by CTest)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import List, Optional, Sequence

_LISTENING = re.compile(r"serve: listening on ([0-9.]+):(\d+)")
# How long a starting server may take to listen [s]: it opens SQLite and binds; seconds on
# a loaded 2-core machine.
READY_TIMEOUT_S = 30.0


def bin_dir() -> Path:
    path = os.environ.get("BASINTWIN_BIN_DIR")
    if not path:
        raise RuntimeError("BASINTWIN_BIN_DIR is not set (CTest sets it to <build>/bin)")
    return Path(path)


def artifacts_dir(name: str) -> Path:
    """A folder that outlives the test (for logs and figures to look at), under
    BASINTWIN_TEST_ARTIFACTS, else a temporary folder."""
    root = os.environ.get("BASINTWIN_TEST_ARTIFACTS")
    path = Path(root) / name if root else Path(tempfile.mkdtemp(prefix=f"basintwin-{name}-"))
    path.mkdir(parents=True, exist_ok=True)
    return path


class ServerProcess:
    """``basintwin-server serve`` on 127.0.0.1 with its own data directory."""

    def __init__(self, extra_args: Sequence[str] = (), workers: int = 2, *,
                 program: str = "basintwin-server", data_dir: Optional[Path] = None,
                 listen: str = "127.0.0.1:0", log_name: str = "server.log"):
        """``program`` may be ``basintwin-server-testbed`` (the same serve code over the sine
        test engine); ``data_dir`` and ``listen`` given: a restart where its clients expect it."""
        self.data_dir = data_dir or Path(tempfile.mkdtemp(prefix="basintwin-pytest-"))
        self.log_path = self.data_dir / log_name
        self._log = open(self.log_path, "wb")
        args = [str(bin_dir() / program), "serve", "--data-dir", str(self.data_dir),
                "--grpc-listen", listen, "--workers", str(workers), *extra_args]
        self.process = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=self._log,
                                        stderr=subprocess.STDOUT)
        self.address = self._wait_for_port()

    def _wait_for_port(self) -> str:
        deadline = time.monotonic() + READY_TIMEOUT_S
        while time.monotonic() < deadline:
            found = _LISTENING.search(self.log())
            if found:
                return f"{found.group(1)}:{found.group(2)}"
            if self.process.poll() is not None:
                raise RuntimeError(f"basintwin-server exited with {self.process.returncode} "
                                   f"before it listened:\n{self.log()}")
            time.sleep(0.05)
        self.stop()
        raise RuntimeError(f"basintwin-server did not listen within {READY_TIMEOUT_S} s:\n"
                           f"{self.log()}")

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def stop(self, grace_s: float = 15.0) -> Optional[int]:
        """SIGTERM (the server drains), SIGKILL past ``grace_s``; returns the exit status."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()
        return self.process.returncode

    def kill(self) -> None:
        """kill -9: no chance to drain or flush."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._log.close()

    def cleanup(self) -> None:
        self.stop()
        shutil.rmtree(self.data_dir, ignore_errors=True)


def run_cli(server: str, args: List[str], timeout_s: float = 300.0) -> subprocess.CompletedProcess:
    """The real ``basintwin --server SERVER ARGS...``; stdout and stderr captured as text."""
    return subprocess.run([str(bin_dir() / "basintwin"), "--server", server, *args],
                          stdin=subprocess.DEVNULL, capture_output=True, text=True,
                          timeout=timeout_s)
