"""Common, files (gen/ctgen/common/files.py): every output is written atomically, complete or
absent, and an existing file survives any failure (docs/contracts.md, "Output files")."""

from __future__ import annotations

import contextlib

import pytest

from ctgen.common import files


class Boom(Exception):
    pass


def test_write_text_writes_utf8_with_newlines(tmp_path):
    target = tmp_path / "sub" / "out.txt"  # the folder is created
    assert files.write_text(target, "a\nμ\n") == target
    assert target.read_bytes() == b"a\n\xce\xbc\n"
    assert sorted(p.name for p in target.parent.iterdir()) == ["out.txt"]


def test_write_text_replaces_an_existing_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    files.write_text(target, "new")
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_an_exception_inside_staged_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "plot.png"
    target.write_bytes(b"old")
    with pytest.raises(Boom), files.staged(target) as temporary:
        assert temporary.parent == tmp_path and temporary != target
        assert temporary.suffix == ".png"  # savefig picks the format from the suffix
        temporary.write_bytes(b"half")
        raise Boom
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plot.png"]


def test_an_exception_inside_staged_creates_nothing_new(tmp_path):
    target = tmp_path / "new.csv"
    with pytest.raises(Boom), files.staged(target) as temporary:
        temporary.write_text("t,q1\n0,")
        raise Boom
    assert list(tmp_path.iterdir()) == []


def test_staged_renames_into_place_on_success(tmp_path):
    target = tmp_path / "out.bin"
    with files.staged(target) as temporary:
        temporary.write_bytes(b"\x00\x01")
        assert not target.exists()  # nothing is visible before the block ends
    assert target.read_bytes() == b"\x00\x01"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


def test_write_text_failure_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(TypeError):
        files.write_text(target, 12345)  # not text: fails while the temporary is written
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_write_folder_writes_every_file(tmp_path):
    folder = tmp_path / "generated" / "arm"
    contents = {"arm.h": "/* h */\n", "arm.c": "int x;\n", "CMakeLists.txt": "project(arm C)\n"}
    written = files.write_folder(folder, contents)
    assert sorted(written) == sorted(folder / name for name in contents)
    for name, text in contents.items():
        assert (folder / name).read_text() == text
    # No staging folder is left beside it.
    assert sorted(p.name for p in folder.parent.iterdir()) == ["arm"]


def test_write_folder_replaces_its_files_and_keeps_others(tmp_path):
    folder = tmp_path / "arm"
    folder.mkdir()
    (folder / "arm.c").write_text("old")
    (folder / "notes.txt").write_text("mine")
    files.write_folder(folder, {"arm.c": "new"})
    assert (folder / "arm.c").read_text() == "new"
    assert (folder / "notes.txt").read_text() == "mine"


def test_write_folder_failure_leaves_the_folder_as_it_was(tmp_path):
    folder = tmp_path / "arm"
    folder.mkdir()
    (folder / "a.c").write_text("old a")
    (folder / "b.h").write_text("old b")
    with pytest.raises(TypeError):
        # "a.c" is staged first (sorted order), then "b.h" fails: nothing may be moved in.
        files.write_folder(folder, {"a.c": "new a", "b.h": None})
    assert (folder / "a.c").read_text() == "old a"
    assert (folder / "b.h").read_text() == "old b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm"]


def test_write_folder_failure_creates_no_folder(tmp_path):
    with pytest.raises(TypeError):
        files.write_folder(tmp_path / "arm", {"a.c": "x", "b.h": None})
    assert list(tmp_path.iterdir()) == []


# -- the folder swap of write_folder ------------------------------------------------------


def test_write_folder_keeps_the_other_files_of_the_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "sub").mkdir()
    (out / "sub" / "x").write_text("deep")
    (out / "a.c").write_text("old")
    files.write_folder(out, {"a.c": "new\n", "b.h": "b\n"})
    assert (out / "a.c").read_text() == "new\n" and (out / "b.h").read_text() == "b\n"
    assert (out / "notes.txt").read_text() == "mine" and (out / "sub" / "x").read_text() == "deep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging or old copy left


def test_a_failed_write_leaves_the_old_set_whole(tmp_path):
    out = tmp_path / "out"
    files.write_folder(out, {"a.c": "1\n", "b.h": "1\n"})
    with pytest.raises(TypeError):
        files.write_folder(out, {"a.c": "2\n", "b.h": object()})
    assert (out / "a.c").read_text() == "1\n" and (out / "b.h").read_text() == "1\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_kill_between_the_renames_is_repaired_by_the_next_write(tmp_path):
    """Killed after the old folder was renamed away and before the new one came in: the
    folder is missing, its contents wait under the old-prefix name, a stage is half done."""
    out = tmp_path / "out"
    old = tmp_path / f"{files.OLD_PREFIX}out-abc123"
    old.mkdir()
    (old / "a.c").write_text("before\n")
    (old / "keep.txt").write_text("mine")
    stage = tmp_path / f"{files.STAGE_PREFIX}out-def456"
    stage.mkdir()
    (stage / "a.c").write_text("trunc")
    files.recover(out)
    assert (out / "a.c").read_text() == "before\n" and (out / "keep.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    files.write_folder(out, {"a.c": "after\n"})
    assert (out / "a.c").read_text() == "after\n" and (out / "keep.txt").read_text() == "mine"


def test_a_folder_in_the_way_of_a_file_is_never_deleted(tmp_path):
    out = tmp_path / "out"
    (out / "b.h").mkdir(parents=True)
    (out / "b.h" / "inside").write_text("x")
    with pytest.raises(IsADirectoryError):
        files.write_folder(out, {"a.c": "1\n", "b.h": "1\n"})
    assert (out / "b.h" / "inside").read_text() == "x" and not (out / "a.c").exists()


def test_a_file_where_the_folder_should_be_is_refused(tmp_path):
    target = tmp_path / "out"
    target.write_text("a file")
    with pytest.raises(NotADirectoryError):
        files.write_folder(target, {"a.c": "1\n"})
    assert target.read_text() == "a file"


def test_a_killed_write_leaves_nothing_for_long(tmp_path):
    """A process killed while writing run.csv leaves .run.csv.XXXXXXXX.csv; the next write
    of run.csv removes it (and nothing else)."""
    (tmp_path / ".run.csv.k1llEd_1.csv").write_text("trunc")
    (tmp_path / ".other.csv.abcdefgh.csv").write_text("not ours to touch")
    files.write_text(tmp_path / "run.csv", "t\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.csv.abcdefgh.csv", "run.csv"]


# -- read_input: inputs are read bounded, never blocking on a FIFO or draining a device --

#: Seconds a read may take before it counts as a hang (each read here is of a few bytes).
HANG_SECONDS = 10


@pytest.fixture
def no_hang():
    """Fail (SIGALRM) instead of blocking the test run forever."""
    import signal

    def hang(signum, frame):
        raise AssertionError(f"read_input blocked for {HANG_SECONDS} s")

    previous = signal.signal(signal.SIGALRM, hang)
    signal.alarm(HANG_SECONDS)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


def test_read_input_reads_a_file_and_a_pipe(tmp_path, no_hang):
    import os

    path = tmp_path / "in.csv"
    path.write_bytes(b"t,q\n0,1\n")
    assert files.read_input(path, "the trajectory", 1.0) == b"t,q\n0,1\n"
    # a pipe as the shell's <(command) gives it: /dev/fd/N
    read_end, write_end = os.pipe()
    try:
        os.write(write_end, b"t,q\n0,2\n")
        os.close(write_end)
        assert files.read_input(f"/dev/fd/{read_end}", "the trajectory", 1.0) == b"t,q\n0,2\n"
    finally:
        os.close(read_end)


def test_read_input_does_not_block_on_a_fifo_without_writer(tmp_path, no_hang):
    import os

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    assert files.read_input(fifo, "the trajectory", 1.0) == b""


@pytest.mark.parametrize("path, problem", [
    ("/dev/zero", "cannot read URDF: not a regular file or a pipe"),
    (".", "cannot read URDF: Is a directory"),
    ("none.urdf", "cannot read URDF: No such file or directory"),
])
def test_read_input_refuses_what_is_not_a_file(tmp_path, monkeypatch, path, problem, no_hang):
    from ctgen.common.errors import SpecError

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SpecError) as error:
        files.read_input(path, "URDF", 1.0)
    assert str(error.value) == f"{path}: {problem}"


def test_read_input_stops_at_its_limit(tmp_path, no_hang):
    import os
    import threading

    from ctgen.common.errors import SpecError

    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * 1001)
    with pytest.raises(SpecError, match="big.toml: is larger than 0.001 MB, the most ctgen reads of spec"):
        files.read_input(big, "spec", 0.001)
    assert files.read_input(big, "spec", 0.002) == b"#" * 1001
    # a pipe has no size to check first: the read stops after the limit
    read_end, write_end = os.pipe()

    def endless():
        with contextlib.suppress(OSError):  # EPIPE or EBADF once the test closes the pipe
            while True:
                os.write(write_end, b"#" * 4096)

    writer = threading.Thread(target=endless, daemon=True)
    writer.start()
    try:
        with pytest.raises(SpecError, match="is larger than 0.01 MB"):
            files.read_input(f"/dev/fd/{read_end}", "spec", 0.01)
    finally:
        os.close(read_end)
        writer.join(HANG_SECONDS)
        os.close(write_end)


def test_a_written_file_has_the_mode_open_would_give(tmp_path):
    """Not mkstemp's 0600: an output others may read under the usual umask 022."""
    import os
    import stat

    mask = os.umask(0o022)
    try:
        written = files.write_text(tmp_path / "run.csv", "t\n")
        with files.staged(tmp_path / "plot.png") as temporary:
            temporary.write_bytes(b"png")
    finally:
        os.umask(mask)
    for path in (written, tmp_path / "plot.png"):
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, oct(path.stat().st_mode)


# -- publish_once: immutable cache entries, shared by processes ------------------------------


def test_publish_once_writes_a_whole_folder_and_nothing_beside_it(tmp_path):
    entry = tmp_path / "key"
    files.publish_once(entry, {"a.c": "int a;\n", "m.json": "{}\n"}, "m.json")
    assert sorted(p.name for p in entry.iterdir()) == ["a.c", "m.json"]
    assert (entry / "a.c").read_text() == "int a;\n" and [p.name for p in tmp_path.iterdir()] == ["key"]


def test_publish_once_keeps_the_copy_published_first(tmp_path):
    entry = tmp_path / "key"
    files.publish_once(entry, {"a.c": "first\n", "m.json": "{}\n"}, "m.json")
    files.publish_once(entry, {"a.c": "second\n", "m.json": "{}\n"}, "m.json")
    assert (entry / "a.c").read_text() == "first\n" and [p.name for p in tmp_path.iterdir()] == ["key"]


_RACER = """
import sys
from ctgen.common import files
for i in range(int(sys.argv[2])):
    files.publish_once(f"{sys.argv[1]}/k{i % 5}", {"a.c": "x" * 100000, "m.json": "{}"}, "m.json")
    entry = f"{sys.argv[1]}/k{i % 5}"
    assert open(entry + "/a.c").read() == "x" * 100000 and open(entry + "/m.json").read() == "{}"
"""


def test_processes_publishing_the_same_entries_each_see_them_whole(tmp_path):
    """Two processes publishing the same five entries 40 times each, reading each back at
    once: no missing file, no partial one (write_folder's swap, used for the cache before,
    made readers of another process's entry find it missing a hundred times a run)."""
    import subprocess
    import sys

    racers = [subprocess.Popen([sys.executable, "-c", _RACER, str(tmp_path), "40"], stderr=subprocess.PIPE, text=True)
              for _ in range(2)]
    errors = [r.communicate(timeout=120)[1] for r in racers]
    assert [r.returncode for r in racers] == [0, 0], errors
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"k{i}" for i in range(5)]
