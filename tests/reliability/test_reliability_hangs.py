"""Hangs and tracebacks of ``--scheduler`` (issue 37, class 5): an address whose server is not a Dask
scheduler gives one clear error within the connect timeout (twice it: one for the connection, one
for the handshake), never a wait for TCP to give up; a malformed address is refused at once, with no
traceback of a half-built Dask client after it.

The servers are local sockets in a thread of the test: one that accepts and never answers (a stuck
process, or an HTTP server waiting for a request line), and one that answers every connection with
an HTTP error (what Dask reads as a frame count of 3 EiB).
"""

from __future__ import annotations

import functools
import socket
import subprocess
import sys
import threading
import time
from typing import Iterator

import pytest

from docvo.cli import main
from docvo.study.execution import Execution, SchedulerUnreachable, Task, run_tasks, task_digest
from docvo.testing.campaign_tasks import seeded_eigenvalues

#: A regression (a hang) fails the test instead of stalling the suite.
pytestmark = pytest.mark.timeout(60)

#: The connect timeout of these tests (seconds): an answerless server is given up after twice it.
TIMEOUT_S = 1.0

#: What a web server answers to bytes it cannot parse.
HTTP_ERROR = b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"

STUDY = ["study", "--preset", "basin", "--scene", "plane", "--size", "32x16", "--frames", "4", "--pairs", "2", "--trials", "1",
         "--no-progress"]


def _serve(greeting: bytes | None) -> Iterator[str]:
    """A TCP server on a free local port that accepts every connection and sends ``greeting`` (None:
    nothing), keeping the connection open; yields its address, closed afterwards."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held: list[socket.socket] = []

    def accept() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:  # the server socket was closed: the test is over
                return
            if greeting is not None:
                conn.sendall(greeting)
            held.append(conn)

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        server.close()
        for conn in held:
            conn.close()


@pytest.fixture
def silent_server() -> Iterator[str]:
    """The address of a server that accepts and never answers."""
    yield from _serve(None)


@pytest.fixture
def http_server() -> Iterator[str]:
    """The address of a server that answers every connection with an HTTP error."""
    yield from _serve(HTTP_ERROR)


def _one_task() -> list[Task]:
    return [Task("seed0", seeded_eigenvalues, (0, 8, 0.0, None), task_digest("eigen", 0))]


def test_a_server_that_never_answers_times_out_naming_the_address(silent_server, tmp_path) -> None:
    """A server that accepts the connection and never answers Dask's handshake: SchedulerUnreachable
    within twice the connect timeout (plus slack), naming the address, the handshake and what to check."""
    started = time.monotonic()
    with pytest.raises(SchedulerUnreachable) as info:
        run_tasks(_one_task(), tmp_path, Execution(scheduler=silent_server, connect_timeout_s=TIMEOUT_S, progress=False))
    assert time.monotonic() - started < 2 * TIMEOUT_S + 3.0
    message = str(info.value)
    assert f"the server at {silent_server} accepted a connection but did not answer Dask's handshake" in message
    assert "check the address" in message and "leave out --scheduler" in message and "\n" not in message


def test_an_http_answer_is_not_reported_as_out_of_memory(http_server, tmp_path) -> None:
    """A server that answers in another protocol: SchedulerUnreachable saying so, not the MemoryError
    Dask raises when it reads the answer's bytes as a frame count."""
    with pytest.raises(SchedulerUnreachable) as info:
        run_tasks(_one_task(), tmp_path, Execution(scheduler=http_server, connect_timeout_s=TIMEOUT_S, progress=False))
    message = str(info.value)
    assert f"the server at {http_server} answered, but not in Dask's protocol" in message
    assert "EiB" not in message and "check the address" in message


def test_the_command_gives_one_line_for_a_silent_scheduler(silent_server, tmp_path, capsys, monkeypatch) -> None:
    """``docvo study --scheduler`` at a server that never answers: exit 1, one line naming the
    address, no traceback (the command's connect timeout shortened for the test)."""
    monkeypatch.setattr("docvo.cli.study.Execution", functools.partial(Execution, connect_timeout_s=TIMEOUT_S))
    started = time.monotonic()
    assert main([*STUDY, "--scheduler", silent_server, "--out", str(tmp_path / "out")]) == 1
    assert time.monotonic() - started < 2 * TIMEOUT_S + 5.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("docvo study: error: the server at " + silent_server), err


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:notaport", "127.0.0.1", "tcp://", "http://127.0.0.1:8786",
                                     "tcp://127.0.0.1:99999"])
def test_a_malformed_address_is_one_line_without_a_traceback(address, tmp_path) -> None:
    """A real process (what a shell sees): exit 1 at once, one line naming the address and the flag,
    and no ``Client.__del__`` traceback or wait after it; nothing is written to ``--out``."""
    started = time.monotonic()
    out = subprocess.run([sys.executable, "-m", "docvo.cli", *STUDY, "--scheduler", address, "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=60)
    elapsed = time.monotonic() - started
    assert out.returncode == 1 and out.stderr.count("\n") == 1, out.stderr
    assert out.stderr.startswith(f"docvo study: error: scheduler={address!r} is not a Dask scheduler address")
    assert "(--scheduler)" in out.stderr and "Traceback" not in out.stderr and "Exception ignored" not in out.stderr
    assert not (tmp_path / "out").exists()
    assert elapsed < 30, f"took {elapsed:.0f} s"  # the import of torch and Dask; the old code waited 10 s more


def test_a_malformed_address_is_refused_before_connecting() -> None:
    """The address is refused when the Execution is made, before anything connects."""
    started = time.monotonic()
    with pytest.raises(ValueError, match=r"scheduler='tcp://h:x' is not a Dask scheduler address"):
        Execution(scheduler="tcp://h:x")
    assert time.monotonic() - started < 2.0
