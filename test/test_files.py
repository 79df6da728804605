"""shroudfan_sim.io.files: outputs written whole or not at all, bounded UTF-8 reads."""

import os

import pytest

from shroudfan_sim.io import files


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


def test_atomic_write_replaces_with_the_usual_permissions(tmp_path):
    dest = tmp_path / "a.json"
    dest.write_text("old")
    files.atomic_write_text(dest, "new")
    assert dest.read_text() == "new" and os.listdir(tmp_path) == ["a.json"]
    assert dest.stat().st_mode & 0o777 == 0o666 & ~_umask()


def test_atomic_write_failure_leaves_the_old_file_and_no_temporary(tmp_path):
    dest = tmp_path / "t.parquet"
    dest.write_text("old")
    seen = []

    def bad(tmp):
        seen.append(tmp)
        assert tmp.endswith(".parquet") and os.path.dirname(tmp) == str(tmp_path)
        open(tmp, "w").write("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        files.atomic_write(dest, bad)
    assert dest.read_text() == "old" and os.listdir(tmp_path) == ["t.parquet"]
    assert os.path.basename(seen[0]).startswith(".t.parquet.")


def test_leftovers_are_the_temporaries_only(tmp_path):
    tmp = files.temporary_file(tmp_path / "chunk-00001.parquet")
    (tmp_path / "chunk-00002.parquet").write_text("done")
    (tmp_path / ".other.tmp").write_text("x")
    assert files.leftovers(str(tmp_path), "chunk-*") == [tmp]


def test_staged_all_or_nothing(tmp_path):
    a, d = tmp_path / "a.png", tmp_path / "out" / "sub"
    with files.Staged() as st:
        open(st.file(str(a)), "w").write("a")
        with open(os.path.join(st.directory(str(d)), "r.md"), "w") as f:
            f.write("r")
    assert os.listdir(tmp_path) == []  # no commit: nothing
    with files.Staged() as st:
        open(st.file(str(a)), "w").write("a")
        with open(os.path.join(st.directory(str(d)), "r.md"), "w") as f:
            f.write("r")
        st.commit()
    assert a.read_text() == "a" and (d / "r.md").read_text() == "r"
    assert sorted(os.listdir(tmp_path)) == ["a.png", "out"]


def test_read_text_bounded_and_utf8(tmp_path):
    p = tmp_path / "x.yaml"
    p.write_bytes("\ufeffa: 1\n".encode())
    assert files.read_text(p, 100) == "\ufeffa: 1\n"
    with pytest.raises(files.TooLarge, match="larger than 5 bytes"):
        files.read_text(p, 5)
    assert str(files.TooLarge(16 * 2**20)) == "larger than 16 MB"
    p.write_bytes(b"a: 1\nb: \xe9\n")
    with pytest.raises(files.NotUtf8, match=r"byte 0xe9 on line 2"):
        files.read_text(p, 100)
    with pytest.raises(OSError):
        files.read_text(tmp_path / "none", 100)
