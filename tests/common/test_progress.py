"""Progress on the terminal (ctgen.common.progress): drawn when standard error is a terminal,
never in a pipe or with --quiet. A verb is driven through a pseudo-terminal."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from ctgen.common import progress

#: What ``ctgen generate`` shows while it derives (ctgen.commands.generate).
STAGE = "deriving and emitting planar2's C"


def _run(argv: list[str], terminal: bool) -> str:
    """``ctgen ARGV`` with standard error on a pseudo-terminal or a pipe; all it wrote there."""
    command = [sys.executable, "-m", "ctgen", *argv]
    if not terminal:
        return subprocess.run(command, capture_output=True, text=True, timeout=300).stderr
    leader, follower = os.openpty()
    try:
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=follower, stdin=subprocess.DEVNULL)
    finally:
        os.close(follower)
    chunks = []
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the other end closed (Linux: EIO)
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(leader)
    assert process.wait(timeout=300) == 0
    return b"".join(chunks).decode(errors="replace")


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="no pseudo-terminals here")
def test_generate_shows_its_derivation_on_a_terminal(tmp_path):
    assert STAGE in _run(["generate", "planar2", "-o", str(tmp_path / "out"), "--force"], terminal=True)


def test_nothing_is_drawn_in_a_pipe_or_with_quiet(capsys, monkeypatch):
    """Standard error a pipe (pytest's capture): nothing; a terminal with --quiet: nothing."""
    with progress.stage("a step"), progress.bar("a bar", 3) as shown:
        shown.update(3)
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert progress.enabled()
    progress.set_quiet(True)
    try:
        assert not progress.enabled()
    finally:
        progress.set_quiet(False)
