"""Recording a rosbag2 from a process that may be killed or find the disk full: the process
that hears the messages (sim_node's ``record_bag``, `shroudfan-sim record`) streams them to
a bag-writer process of its own, which owns the bag (io/bag_file.py).

    BagRecorder (the producer)  --pipe: framed CDR messages-->  the writer: BagFile

* A kill of the producer (SIGKILL, an OOM kill) costs at most the messages it had not yet
  handed to the pipe (``PUSH_PERIOD``, 50 ms; the kernel keeps what is in the pipe): the
  writer reads to the end of the pipe and closes the bag as on a clean stop (the full mcap
  summary, sqlite3 metadata), so the bag needs no recover step.  The writer is in a session
  of its own, so a terminal's Ctrl-C reaches the producer only, which stops it in order.
* A kill of the writer itself loses at most its last flush period (0.5 s, BagFile).
* A failed write (a full disk, a file-size limit) ends the bag where its last flush left it,
  rows and metadata in agreement (BagFile.abandon); the writer prints one line saying why
  and exits; the producer reports that line once, through ``on_stop``, and goes on without
  recording: the simulation never stops for its recording.

The pipe carries frames: b"C" u16 id, u16 n, "topic\\0type" (a new connection); b"M" u16 id,
i64 stamp_ns, u32 n, data (a message); b"F" (flush and answer "flushed").  The writer answers
on its stdout: "ready", "flushed", then "closed N" or "error: ..." as its last line.

    python -m shroudfan_sim.io.recorder recover DIR      (see io/bag_file.py)
"""

from __future__ import annotations

import fcntl
import os
import select
import struct
import subprocess
import sys
import threading
import time

PUSH_PERIOD = 0.05  # s: the most a producer holds messages before handing them on
PUSH_BYTES = 1 << 16
PIPE_BYTES = 1 << 20  # the pipe's capacity asked of the kernel
START_TIMEOUT = 60.0  # s: the writer's start (imports) on a loaded machine
_MSG = struct.Struct("<HqI")
_CONN = struct.Struct("<HH")


class BagRecorder:
    """The producer's side: ``write_raw`` one serialised message, ``flush`` (everything so far
    on disk), ``close``.  ValueError at construction if the bag cannot be created (the
    writer's one line).  ``on_stop(line)`` is called once if the writer stops on its own (a
    failed write); ``stopped`` then holds the line."""

    def __init__(self, path, storage="sqlite3", on_stop=None):
        self.path = str(path)
        self.storage = storage
        self.on_stop = on_stop or (lambda line: print(line, file=sys.stderr, flush=True))
        self.stopped = None
        self.count = 0  # messages handed on (none once the writer stopped)
        self._ids = {}
        self._buf = bytearray()
        self._last_push = time.monotonic()
        self._lock = threading.Lock()
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "shroudfan_sim.io.recorder", "write", self.path, storage],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            start_new_session=True,  # a Ctrl-C of the terminal goes to the producer only
            bufsize=0,
        )
        try:
            fcntl.fcntl(self._proc.stdin.fileno(), fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        except OSError:
            pass  # the system's limit: the default 64 kB pipe only slows a burst
        line = self._answer(START_TIMEOUT)
        if line != "ready":
            self._proc.stdin.close()
            self._proc.wait(timeout=30)
            raise ValueError(line.removeprefix("error: ") or f"bag '{self.path}': no writer")
        self._closed = threading.Event()
        self._pusher = threading.Thread(target=self._push_loop, daemon=True)
        self._pusher.start()

    # -- the producer's side ------------------------------------------------------------------
    def write_raw(self, topic, msgtype, data, stamp_ns):
        """One serialised (CDR) message of type ``msgtype`` ('pkg/msg/Name') at ``stamp_ns``;
        the ROS side serialises (nodes.wire.record_message for a message object)."""
        if self.stopped is not None:
            return
        if not topic.startswith("/"):
            topic = "/" + topic
        with self._lock:
            cid = self._ids.get(topic)
            if cid is None:
                cid = self._ids[topic] = len(self._ids)
                name = f"{topic}\0{msgtype}".encode()
                self._buf += b"C" + _CONN.pack(cid, len(name)) + name
            data = bytes(data)
            self._buf += b"M" + _MSG.pack(cid, int(stamp_ns), len(data)) + data
            self.count += 1
            if len(self._buf) >= PUSH_BYTES:
                self._push()

    def flush(self, timeout=30.0):
        """Everything written so far on disk (the writer flushed it); False if the writer has
        stopped."""
        with self._lock:
            self._buf += b"F"
            self._push()
            if self.stopped is not None:
                return False
            line = self._answer(timeout)
        if line == "flushed":
            return True
        self._writer_stopped(line)
        return False

    def close(self, timeout=60.0):
        """Hand on the rest, let the writer close the bag; the number of messages it holds
        (None if the writer stopped on its own)."""
        if getattr(self, "_closed", None) is None or self._closed.is_set():
            return None
        self._closed.set()
        with self._lock:
            self._push()
            try:
                self._proc.stdin.close()
            except OSError:
                pass
        line = ""
        for _ in range(100):
            nxt = self._answer(timeout)
            if not nxt:
                break
            line = nxt
        try:
            self._proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self._proc.kill()
        if line.startswith("closed "):
            return int(line.split()[1])
        self._writer_stopped(line)
        return None

    def _push_loop(self):
        while not self._closed.wait(PUSH_PERIOD / 2):
            if self._buf and time.monotonic() - self._last_push >= PUSH_PERIOD:
                with self._lock:
                    self._push()

    def _push(self):
        """Hand the buffer to the pipe (under the lock)."""
        self._last_push = time.monotonic()
        if not self._buf or self.stopped is not None:
            self._buf.clear()
            return
        try:
            self._proc.stdin.write(self._buf)
        except (BrokenPipeError, OSError, ValueError):
            self._buf.clear()
            self._writer_stopped(self._last_line())
            return
        self._buf.clear()

    def _answer(self, timeout):
        """The writer's next line ('' at its end or after ``timeout`` s)."""
        out = self._proc.stdout
        line = b""
        t_end = time.monotonic() + timeout
        while not line.endswith(b"\n"):
            left = t_end - time.monotonic()
            if left <= 0 or not select.select([out], [], [], left)[0]:
                break
            ch = out.read(1)
            if not ch:
                break
            line += ch
        return line.decode(errors="replace").strip()

    def _last_line(self):
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
        rest = self._proc.stdout.read().decode(errors="replace").strip().splitlines()
        errors = [x for x in rest if x.startswith("error: ")]
        return errors[-1] if errors else (rest[-1] if rest else "")

    def _writer_stopped(self, line):
        if self.stopped is not None:
            return
        line = line.removeprefix("error: ") or (
            f"the bag writer of '{self.path}' ended (exit code {self._proc.poll()})"
        )
        self.stopped = f"recording stopped: {line}"
        self.on_stop(self.stopped)


# -- the writer's side ------------------------------------------------------------------------
def write(path, storage, inp=0, out=None):
    """The writer process: frames from ``inp`` (a file descriptor) into the bag at ``path``
    until the end of the stream; exit code 0, or 1 after a failed write (one line)."""
    import signal

    from .bag_file import BagFile

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the producer decides when it ends
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # nobody left to answer: end quietly
    out = out or sys.stdout

    def say(line):
        out.write(line + "\n")
        out.flush()

    try:
        bag = BagFile(path, storage=storage)
    except ValueError as exc:
        say(f"error: {exc}")
        return 2
    say("ready")
    conns, buf, pos = {}, bytearray(), 0
    try:
        while True:
            if select.select([inp], [], [], bag.flush_due_in())[0]:
                chunk = os.read(inp, 1 << 20)
                if not chunk:
                    break
                buf += chunk
                pos = _frames(buf, pos, conns, bag, say)
                del buf[:pos]
                pos = 0
            if bag.flush_due_in() == 0.0:
                bag.flush()
        n = sum(bag.writer.counts.values())
        bag.close()
    except Exception as exc:  # noqa: BLE001 - a full disk above all: one line, a readable bag
        what = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        try:
            kept = bag.abandon()
            say(f"error: writing bag '{path}' failed ({what}); it ends with {kept} messages")
        except Exception as exc2:  # noqa: BLE001 - the one line is the point
            say(f"error: writing bag '{path}' failed ({what}); repairing it failed ({exc2})")
        return 1
    say(f"closed {n}")
    return 0


def _frames(buf, pos, conns, bag, say):
    """Write the complete frames of ``buf`` from ``pos`` on; the position after them."""
    end = len(buf)
    while pos < end:
        kind = buf[pos]
        if kind == 0x4D:  # M
            if pos + 1 + _MSG.size > end:
                break
            cid, stamp, n = _MSG.unpack_from(buf, pos + 1)
            start = pos + 1 + _MSG.size
            if start + n > end:
                break
            topic, msgtype = conns[cid]
            bag.write_raw(topic, msgtype, buf[start : start + n], stamp)
            pos = start + n
        elif kind == 0x43:  # C
            if pos + 1 + _CONN.size > end:
                break
            cid, n = _CONN.unpack_from(buf, pos + 1)
            start = pos + 1 + _CONN.size
            if start + n > end:
                break
            conns[cid] = bytes(buf[start : start + n]).decode().split("\0")
            pos = start + n
        elif kind == 0x46:  # F
            bag.flush()
            say("flushed")
            pos += 1
        else:
            raise ValueError(f"bag writer: a frame of unknown kind {kind} in the stream")
    return pos


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 3 and argv[0] == "write":
        return write(argv[1], argv[2])
    if len(argv) != 2 or argv[0] != "recover":
        print("usage: python -m shroudfan_sim.io.recorder recover BAG_DIR", file=sys.stderr)
        return 2
    from .bag_file import recover

    try:
        n = recover(argv[1])
    except (ValueError, OSError) as exc:
        print(f"recover: {exc}", file=sys.stderr)
        return 2
    print(f"{argv[1]}: {n} messages readable")
    return 0


if __name__ == "__main__":
    sys.exit(main())
