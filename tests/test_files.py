"""Common, files (gen/common/files.py): every output is written atomically, complete or
absent, and an existing file survives any failure (DESIGN.md, "Every output file ...")."""

from __future__ import annotations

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
