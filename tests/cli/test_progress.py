"""Progress bars only on a terminal: a piped ``docvo run`` writes no carriage-return updates to its
log, the same run on a pseudo-terminal draws its bar (so the check can fail)."""

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios
import threading

RUN = ["-m", "docvo.cli", "run", "analytic", "--method", "doc", "--frames", "6", "--working-size", "48x16",
       "--iterations", "2", "--error-map-frames", "0", "--map-stride", "8"]
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def test_piped_run_has_no_progress_lines_and_a_terminal_run_has_them(tmp_path):
    piped = subprocess.run([sys.executable, *RUN, "--out", str(tmp_path / "a")], capture_output=True, text=True, timeout=300, env=ENV)
    assert piped.returncode == 0, piped.stderr[-2000:]
    assert "\r" not in piped.stderr and "frame/s" not in piped.stderr
    main_fd, child_fd = pty.openpty()
    # a terminal of 80 columns (a fresh pseudo-terminal has none, and tqdm then draws an empty bar)
    fcntl.ioctl(child_fd, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    chunks = []

    def read_terminal():  # concurrently: what the child wrote is gone once its end closes
        while True:
            try:
                chunk = os.read(main_fd, 65536)
            except OSError:  # the child's end is closed
                return
            if not chunk:
                return
            chunks.append(chunk)

    reader = threading.Thread(target=read_terminal)
    reader.start()
    try:
        tty = subprocess.run([sys.executable, *RUN, "--out", str(tmp_path / "b")], stdout=subprocess.DEVNULL, stderr=child_fd,
                             timeout=300, env=ENV)
    finally:
        os.close(child_fd)
        reader.join(10)
        os.close(main_fd)
    drawn = b"".join(chunks)
    assert tty.returncode == 0
    assert b"\r" in drawn and b"frame/s" in drawn
