"""Files written whole or not at all, and text files read with a size bound.

The files that must never be seen half-written (the command line's outputs, campaign parts
and manifests, a bag's metadata) go through one primitive: the data is written under a
temporary name next to its destination (``.NAME.XXXXXXXX.tmpEXT``: the same file system,
the same extension for writers that choose a format by it) and renamed onto the destination
with os.replace, so a reader sees the old file or the new one, never half of one.
``atomic_write`` does it for one file, ``Staged`` for several files and directories renamed
into place together.  ``read_text`` reads a UTF-8 file of at most a given size.

This module imports nothing from shroudfan_sim (the model reads its files with it).
"""

from __future__ import annotations

import glob
import os
import shutil
import tempfile

_TMP = ".tmp"


def temporary_file(dest) -> str:
    """A new empty file next to ``dest`` (created with the usual permissions, 0666 less the
    umask): its path, to be renamed onto dest by replace() or removed by discard()."""
    d, base = os.path.split(os.fspath(dest))
    ext = os.path.splitext(base)[1]
    for _ in range(100):
        tmp = os.path.join(d, f".{base}.{os.urandom(4).hex()}{_TMP}{ext}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"no free temporary name next to '{dest}'")


def replace(tmp, dest):
    """Rename a temporary file onto its destination (atomic on one file system)."""
    os.replace(tmp, dest)


def discard(tmp):
    """Remove a temporary file, if it is still there."""
    try:
        os.unlink(tmp)
    except OSError:
        pass


def atomic_write(dest, write):
    """``write(tmp_path)`` a file next to ``dest``, then rename it onto dest; on any failure
    (an exception, an interrupt) the temporary is removed and dest left as it was."""
    tmp = temporary_file(dest)
    try:
        write(tmp)
        replace(tmp, dest)
    except BaseException:
        discard(tmp)
        raise


def atomic_write_text(dest, text, encoding="utf-8"):
    """A text file written whole or not at all (atomic_write of ``text``)."""

    def write(tmp):
        with open(tmp, "w", encoding=encoding) as f:
            f.write(text)

    atomic_write(dest, write)


def leftovers(directory, pattern="*"):
    """Temporaries left in ``directory`` by writers killed mid-write (never a finished file)
    for destinations whose names match the glob ``pattern``."""
    return sorted(glob.glob(os.path.join(directory, f".{pattern}.*{_TMP}*")))


class Staged:
    """Outputs written under temporary names next to their destinations and renamed into
    place together by commit(); on any failure (or without commit) they are removed, so a
    command leaves either all of its outputs or none (and never a half-written file)."""

    DIR_PREFIX = ".shroudfan-tmp-"

    def __init__(self):
        self.files, self.dirs = [], []

    def file(self, dest):
        """The temporary path to write the file ``dest`` to."""
        tmp = temporary_file(dest)
        self.files.append((tmp, dest))
        return tmp

    def directory(self, dest):
        """A temporary directory to write the contents of directory ``dest`` to (dest and
        its missing parents are created on commit)."""
        base = dest if os.path.isdir(dest) else existing_ancestor(dest)
        tmp = tempfile.mkdtemp(dir=base, prefix=self.DIR_PREFIX)
        self.dirs.append((tmp, dest))
        return tmp

    def commit(self):
        for tmp, dest in self.files:
            replace(tmp, dest)
        for tmp, dest in self.dirs:
            _move_tree(tmp, dest)
        self.files, self.dirs = [], []

    def abort(self):
        for tmp, _ in self.files:
            discard(tmp)
        for tmp, _ in self.dirs:
            shutil.rmtree(tmp, ignore_errors=True)
        self.files, self.dirs = [], []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.abort()
        return False


def _move_tree(src, dest):
    os.makedirs(dest, exist_ok=True)
    for name in os.listdir(src):
        s, t = os.path.join(src, name), os.path.join(dest, name)
        if os.path.isdir(s) and not os.path.islink(s):
            _move_tree(s, t)
        else:
            replace(s, t)
    os.rmdir(src)


def existing_ancestor(path):
    """``path`` itself if it exists, else its nearest existing ancestor."""
    d = path
    while not os.path.lexists(d):
        parent = os.path.dirname(d)
        if parent == d:
            break
        d = parent
    return d


# --- reading -------------------------------------------------------------------------------


class TextFileError(ValueError):
    """A file that is not a UTF-8 text of the allowed size (str: what is wrong with it)."""


class TooLarge(TextFileError):
    def __init__(self, limit):
        self.limit = limit
        size = f"{limit // 2**20} MB" if limit >= 2**20 else f"{limit} bytes"
        super().__init__(f"larger than {size}")


class NotUtf8(TextFileError):
    def __init__(self, byte, line):
        self.byte, self.line = byte, line
        super().__init__(f"not UTF-8 text (byte 0x{byte:02x} on line {line})")


def read_lines(path, limit, what="") -> list:
    """The lines of a UTF-8 text file of at most ``limit`` bytes (any newline convention), a
    ValueError naming the file (``what`` before its path) when it is larger or not UTF-8;
    OSError when it cannot be read."""
    try:
        text = read_text(path, limit)
    except TextFileError as exc:
        raise ValueError(f"{what}{path}: {exc}") from None
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


def read_text(path, limit) -> str:
    """The text of a UTF-8 file of at most ``limit`` bytes (a leading byte-order mark is
    kept); TooLarge or NotUtf8 otherwise, OSError when it cannot be read."""
    with open(path, "rb") as f:
        raw = f.read(limit + 1)
    if len(raw) > limit:
        raise TooLarge(limit)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise NotUtf8(raw[exc.start], raw[: exc.start].count(b"\n") + 1) from None
