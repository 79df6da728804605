"""One rosbag2 on disk, written with the pure-Python rosbags writer from CDR bytes exactly
as they travel on the wire: version 8 bags (sqlite3 storage by default, mcap on request),
ros_distro ``jazzy``, fully qualified topic names, readable by `ros2 bag info`, rosbags and
the mcap readers.  The recorder process (io/recorder.py) is this module's one writer.

The bag is readable at every moment up to the last ``flush_period`` (0.5 s), whatever kills
the process writing it:
  * metadata.yaml is written when the bag is opened and rewritten (atomically) at every
    flush with the current message counts;
  * sqlite3: the pending rows are committed at every flush (rollback journal, a page cache
    large enough that nothing uncommitted reaches the file between flushes, no fsync: a
    killed process's writes are in the kernel's cache);
  * mcap: the file ends with a provisional DataEnd record and footer from the moment it is
    opened (summary offset 0: readers scan the chunks); at every flush the pending chunk is
    closed and written together with a new provisional tail in one write over the old tail;
    a clean close writes the full summary.
A write that fails (a full disk, a file-size limit) ends the bag where its last flush left
it: the half-written transaction or chunk is undone, a small reserve file kept in the bag
since its opening is removed to make room, and metadata.yaml is rewritten from what the
storage file holds, so rows and metadata agree (``BagFile.abandon``).
If the writing process died in the middle of a flush (a window of microseconds), run
    python -m shroudfan_sim.io.recorder recover DIR
which rolls back a half-written sqlite3 transaction, cuts a torn mcap tail back to the last
complete chunk, and rewrites metadata.yaml from what the storage file holds.
"""

from __future__ import annotations

import io
import os
import struct
import time

from .files import atomic_write_text

ROS_DISTRO = "jazzy"
# room kept in the bag's directory for the last metadata.yaml after a full disk (a few kB
# per topic; removed at the close)
RESERVE = ".reserve"
RESERVE_BYTES = 1 << 18


class _At(io.BytesIO):
    """An in-memory buffer that reports file offsets starting at ``base``."""

    def __init__(self, base):
        super().__init__()
        self.base = base

    def tell(self):
        return self.base + super().tell()


# DataEnd (op 0x0F, length 4, crc 0) and a Footer with no summary (op 0x02, length 20)
_PROVISIONAL_TAIL = (
    b"\x0f"
    + struct.pack("<QI", 4, 0)
    + b"\x02"
    + struct.pack("<QQQI", 20, 0, 0, 0)
    + b"\x89MCAP0\r\n"
)


class BagFile:
    """A bag being written; every method raises OSError or sqlite3.Error on a failed write
    (the caller then calls abandon())."""

    def __init__(self, path, storage="sqlite3", flush_period=0.5):
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        path = str(path)
        if os.path.exists(path):
            raise ValueError(f"bag directory '{path}' already exists")
        parent = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(parent) or not os.access(parent, os.W_OK | os.X_OK):
            raise ValueError(f"bag directory '{path}': cannot create it in '{parent}'")
        if storage not in ("sqlite3", "mcap"):
            raise ValueError(f"bag storage must be 'sqlite3' or 'mcap', got '{storage}'")
        self.storage = storage
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.writer = Writer(path, version=8, storage_plugin=plugin)
        try:
            self.writer.open()
        except OSError as exc:
            raise ValueError(f"bag directory '{path}': {exc.strerror}") from None
        st = self.writer.storage
        if storage == "sqlite3":
            st.conn.execute("PRAGMA cache_size = -262144")  # 256 MB: no spill between commits
            st.conn.execute("PRAGMA synchronous = OFF")
            st.cursor.execute("UPDATE schema SET ros_distro = ?", (ROS_DISTRO,))
            st.conn.commit()
        else:
            st.bio.flush()
            self._tail = st.bio.tell()
            st.bio.write(_PROVISIONAL_TAIL)  # readable from the start
            st.bio.flush()
            st.bio.seek(self._tail)
        try:
            with open(os.path.join(path, RESERVE), "wb") as f:
                f.write(b"\0" * RESERVE_BYTES)
        except OSError as exc:
            raise ValueError(f"bag directory '{path}': {exc.strerror}") from None
        orig_close = st.close
        # the metadata stored inside the storage file names the distribution too
        st.close = lambda version, metadata: orig_close(
            version, metadata.replace("ros_distro: rosbags", f"ros_distro: {ROS_DISTRO}")
        )
        self.conns = {}
        self.path = path
        self.flush_period = float(flush_period)
        self._last_flush = time.monotonic()
        self._write_metadata()

    # -- writing ------------------------------------------------------------------------------
    def write_raw(self, topic, msgtype, data, stamp_ns):
        """One serialised (CDR) message of type ``msgtype`` ('pkg/msg/Name') at ``stamp_ns``;
        the ROS side serialises (nodes.wire.record_message for a message object)."""
        if self.writer is None:
            return
        if not topic.startswith("/"):
            topic = "/" + topic
        conn = self.conns.get(topic)
        if conn is None:
            conn = self.writer.add_connection(topic, msgtype, typestore=self.typestore)
            self.conns[topic] = conn
        if self.storage == "mcap" and self.writer.storage.chunk.bio.tell() > 2**19:
            self.flush()
        self.writer.write(conn, int(stamp_ns), bytes(data))
        if time.monotonic() - self._last_flush >= self.flush_period:
            self.flush()

    def flush_due_in(self):
        """Seconds until the next flush is due (0 when it is)."""
        return max(0.0, self.flush_period - (time.monotonic() - self._last_flush))

    def flush(self):
        """Make everything written so far survive a kill of this process."""
        if self.writer is None:
            return
        self._last_flush = time.monotonic()
        st = self.writer.storage
        if self.storage == "sqlite3":
            st.conn.commit()
        elif st.chunk.bio.tell():
            real = st.bio
            st.bio = _At(self._tail)
            try:
                st.close_chunk()
                data = st.bio.getvalue()
            finally:
                st.bio = real
            real.seek(self._tail)
            real.write(data + _PROVISIONAL_TAIL)  # one write: the file is valid before and after
            real.flush()
            self._tail += len(data)
            real.seek(self._tail)
        self._write_metadata()

    def _write_metadata(self):
        w = self.writer
        name = self._storage_name()
        counts = {c.id: n for c, n in ((c, w.counts[c.id]) for c in w.connections)}
        write_metadata(
            self.path,
            name,
            self.storage,
            [(c.topic, c.msgtype, c.digest, counts[c.id]) for c in w.connections],
            w.min_timestamp if sum(counts.values()) else 0,
            max(0, w.max_timestamp - w.min_timestamp) if sum(counts.values()) else 0,
        )

    def close(self):
        if self.writer is not None:
            self.writer.close()
            self._write_metadata_after_close()
            self.writer = None
            _remove_reserve(self.path)

    def abandon(self):
        """End the bag after a failed write at its last flush, in agreement with its
        metadata; returns the number of messages it keeps."""
        w, self.writer = self.writer, None
        if w is None:
            return 0
        st = w.storage
        try:
            if st is not None and self.storage == "sqlite3":
                try:
                    st.conn.rollback()
                finally:
                    st.conn.close()  # a failed commit's hot journal: rolled back at the next open
            elif st is not None:
                try:
                    st.bio.close()  # its buffer may hold part of the failed write: cut below
                except OSError:
                    pass
                with open(os.path.join(self.path, self._storage_name()), "r+b") as f:
                    f.truncate(self._tail)
                    f.seek(self._tail)
                    f.write(_PROVISIONAL_TAIL)
        finally:
            _remove_reserve(self.path)
        return recover(self.path)

    def _storage_name(self):
        return os.path.basename(os.path.normpath(self.path)) + (
            ".mcap" if self.storage == "mcap" else ".db3"
        )

    def _write_metadata_after_close(self):
        p = os.path.join(self.path, "metadata.yaml")
        with open(p, encoding="utf-8") as f:
            text = f.read()
        atomic_write_text(p, text.replace("ros_distro: rosbags", f"ros_distro: {ROS_DISTRO}"))


def known_type(msgtype):
    """Whether a message type can be written (its definition is in the jazzy type store)."""
    from rosbags.typesys import Stores, get_typestore

    return msgtype in get_typestore(Stores.ROS2_JAZZY).fielddefs


def message_count(bag):
    """The message count a bag's metadata.yaml gives (0 when it has none or cannot be read):
    how far a recording has come, as another process sees it."""
    import yaml

    try:
        with open(os.path.join(bag, "metadata.yaml"), encoding="utf-8") as f:
            return int(yaml.safe_load(f)["rosbag2_bagfile_information"]["message_count"])
    except (OSError, TypeError, KeyError, ValueError, yaml.YAMLError):
        return 0


def write_metadata(bag, storage_file, storage, topics, start_ns, duration_ns):
    """metadata.yaml of a version 8 rosbag2: topics = [(name, type, rihs01, count)]."""
    import yaml

    count = sum(t[3] for t in topics)
    info = {
        "version": 8,
        "storage_identifier": storage,
        "relative_file_paths": [storage_file],
        "duration": {"nanoseconds": int(duration_ns)},
        "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
        "message_count": int(count),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": n,
                    "type": ty,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": "",
                    "type_description_hash": h,
                },
                "message_count": int(k),
            }
            for n, ty, h, k in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "files": [
            {
                "path": storage_file,
                "starting_time": {"nanoseconds_since_epoch": int(start_ns)},
                "duration": {"nanoseconds": int(duration_ns)},
                "message_count": int(count),
            }
        ],
        "custom_data": None,
        "ros_distro": ROS_DISTRO,
    }
    atomic_write_text(
        os.path.join(bag, "metadata.yaml"),
        yaml.safe_dump({"rosbag2_bagfile_information": info}, default_flow_style=False),
    )


# -- recovery -------------------------------------------------------------------------------
def recover(bag):
    """Make a bag left by a killed recorder readable; returns the number of messages kept."""
    from rosbags.rosbag2.storage_mcap import McapReader
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader
    from rosbags.typesys import Stores, get_typestore

    bag = str(bag)
    _remove_reserve(bag)
    name = os.path.basename(os.path.normpath(bag))
    db, mc = os.path.join(bag, name + ".db3"), os.path.join(bag, name + ".mcap")
    ts = get_typestore(Stores.ROS2_JAZZY)
    if os.path.isfile(db):
        import sqlite3

        con = sqlite3.connect(db)  # a normal open rolls a hot journal back
        con.execute("SELECT count(*) FROM messages").fetchone()
        con.close()
        storage, path, reader = "sqlite3", db, Sqlite3Reader
    elif os.path.isfile(mc):
        _repair_mcap(mc)
        storage, path, reader = "mcap", mc, McapReader
    else:
        raise ValueError(f"'{bag}' holds neither {name}.db3 nor {name}.mcap")
    from pathlib import Path

    r = reader(Path(path))
    r.open()
    try:
        topics = []
        for c in r.connections:
            try:
                digest = c.digest or ts.hash_rihs01(c.msgtype)
            except Exception:  # noqa: BLE001 - a type outside the store
                digest = ""
            topics.append((c.topic, c.msgtype, digest, c.msgcount))
        md = r.metadata
        n = md.message_count
        write_metadata(
            bag,
            os.path.basename(path),
            storage,
            topics,
            md.start_time if n else 0,
            md.duration if n else 0,
        )
    finally:
        r.close()
    return n


def _remove_reserve(bag):
    try:
        os.unlink(os.path.join(bag, RESERVE))
    except OSError:
        pass


def _repair_mcap(path):
    """Cut a torn tail back to the last complete top-level record and close the file with a
    provisional DataEnd + footer."""
    with open(path, "r+b") as f:
        data = f.read()
        if data.endswith(b"\x89MCAP0\r\n") and len(data) > 45 and data[-37] == 0x02:
            return
        pos = 8  # after the magic
        good = pos
        while pos + 9 <= len(data):
            op = data[pos]
            (ln,) = struct.unpack_from("<Q", data, pos + 1)
            end = pos + 9 + ln
            if end > len(data) or op in (0x0F, 0x02):
                break
            pos = end
            good = end
        f.seek(good)
        f.truncate()
        f.write(_PROVISIONAL_TAIL)
