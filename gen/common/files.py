"""Common, files: every output file is written atomically, complete or absent.

A file is written under a temporary name in its own folder and renamed into place only
when complete, so a failure (an exception, a full disk, a killed process) never leaves a
half-written file, and an existing file at that path survives it unchanged.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path


@contextlib.contextmanager
def staged(path: Path | str) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) that becomes ``path`` on success.

    Write the file at the yielded path, for example with ``matplotlib``'s ``savefig``;
    when the block ends normally it is renamed to ``path``, when it raises it is removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def write_text(path: Path | str, text: str) -> Path:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically; return the path."""
    with staged(path) as temporary:
        temporary.write_text(text, encoding="utf-8", newline="\n")
    return Path(path)


def write_folder(folder: Path | str, files: Mapping[str, str]) -> list[Path]:
    """Write every ``{name: text}`` into ``folder``, all staged before any is moved in.

    The files are written into a fresh temporary folder beside ``folder`` first, so a
    failure while writing leaves ``folder`` as it was; then each is renamed into place.
    """
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        for name, text in sorted(files.items()):
            (staging / name).write_text(text, encoding="utf-8", newline="\n")
        folder.mkdir(exist_ok=True)
        written = []
        for name in sorted(files):
            (staging / name).replace(folder / name)
            written.append(folder / name)
        return written
    finally:
        shutil.rmtree(staging, ignore_errors=True)
