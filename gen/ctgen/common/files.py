"""Common, files: every output file is written atomically, complete or absent.

A file is written under a temporary name in its own folder and renamed into place only
when complete, so a failure (an exception, a full disk, a killed process) never leaves a
half-written file, and an existing file at that path survives it unchanged. A folder of
generated files is replaced as a whole (:func:`write_folder`).

Input files are read by :func:`read_input`, bounded: a FIFO without a writer, a device
such as ``/dev/zero`` or a file larger than its limit is one clear error, never a hang or
memory exhausted.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path

from ctgen.common.errors import SpecError
from ctgen.common.pools import sigint_held

#: Bytes read from an input file per system call (MB): large enough to be fast, small
#: enough that reading past the limit costs little.
READ_CHUNK_MB = 16

#: Prefixes of ctgen's own temporary entries beside an output folder; only these are ever
#: cleaned up, so nothing of the user's is touched.
STAGE_PREFIX = ".ctgen-stage-"
OLD_PREFIX = ".ctgen-old-"


@contextlib.contextmanager
def staged_all(paths) -> Iterator[list[Path]]:
    """Temporary paths beside each of ``paths`` (same suffixes), renamed into place together.

    Write every output at its temporary path inside the block; when the block ends
    normally they are all renamed to their real paths, when it raises they are all
    removed, so several outputs of one command appear together or not at all.
    """
    paths = [Path(p) for p in paths]
    temporaries = []
    try:
        for path in paths:
            path.parent.mkdir(parents=True, exist_ok=True)
            _remove_stale_temporaries(path)
            handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
            os.close(handle)
            temporaries.append(Path(name))
        yield temporaries
        mode = 0o666 & ~_umask()  # mkstemp's files are 0600; an output is what open() would make
        for temporary in temporaries:
            os.chmod(temporary, mode)
        with sigint_held():  # a Ctrl-C between two renames would leave one output new, one old
            for temporary, path in zip(temporaries, paths):
                os.replace(temporary, path)
    finally:
        for temporary in temporaries:
            temporary.unlink(missing_ok=True)


def _remove_stale_temporaries(path: Path) -> None:
    """Delete what a killed process left of an earlier staged write of ``path``: the
    temporaries are named ``.<name>.<8 random characters><suffix>`` (tempfile.mkstemp)."""
    for stale in path.parent.glob(f".{glob.escape(path.name)}.{'?' * 8}{glob.escape(path.suffix)}"):
        stale.unlink(missing_ok=True)


@contextlib.contextmanager
def staged(path: Path | str) -> Iterator[Path]:
    """:func:`staged_all` for one path: write at the yielded path (for example with
    ``matplotlib``'s ``savefig``); it becomes ``path`` only if the block succeeds."""
    with staged_all([path]) as (temporary,):
        yield temporary


def write_text(path: Path | str, text: str) -> Path:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically; return the path."""
    with staged(path) as temporary:
        temporary.write_text(text, encoding="utf-8", newline="\n")
    return Path(path)


def _leftovers(folder: Path, prefix: str) -> list[Path]:
    return sorted(folder.parent.glob(f"{prefix}{folder.name}-*"))


def recover(folder: Path) -> None:
    """Undo what a process killed inside :func:`write_folder` left beside ``folder``.

    A half-built staging folder is deleted. If the kill came between the two renames of
    the swap, ``folder`` is missing and its previous contents wait under the old-prefix
    name: they are put back. Any other old copy is deleted.
    """
    folder = Path(folder)
    for stale in _leftovers(folder, STAGE_PREFIX):
        shutil.rmtree(stale, ignore_errors=True)
    old = _leftovers(folder, OLD_PREFIX)
    if old and not folder.exists():
        old[-1].rename(folder)
        old = old[:-1]
    for stale in old:
        shutil.rmtree(stale, ignore_errors=True)


def write_folder(folder: Path | str, files: Mapping[str, str], drop: Iterable[str] = ()) -> list[Path]:
    """Put ``{name: text}`` into ``folder`` as one swap: the old set or the new, never a mix.

    Files of ``folder`` named in ``drop`` (files of an older set that the new one does not
    have) are left out of the new folder, in the same swap.

    A staging folder beside ``folder`` receives a copy of whatever else ``folder`` holds
    and the new files; then ``folder`` is renamed away, the staging folder renamed in and
    the old copy deleted. A failure before the swap leaves ``folder`` untouched; a process
    killed during it leaves what :func:`recover` (run first by the next call) repairs.

    Raises
    ------
    NotADirectoryError
        If ``folder`` exists and is not a folder.
    IsADirectoryError
        If one of the files' names is a folder in ``folder`` (never deleted, even to overwrite).
    OSError
        When the files cannot be written (nothing changes then).
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "exists and is not a folder", str(folder))
    for name in files:
        if (folder / name).is_dir():
            raise IsADirectoryError(errno.EISDIR, "is a folder, where a file would be written", str(folder / name))
    folder.parent.mkdir(parents=True, exist_ok=True)
    recover(folder)
    staging = Path(tempfile.mkdtemp(prefix=f"{STAGE_PREFIX}{folder.name}-", dir=folder.parent))
    try:
        if folder.exists():
            dropped = set(drop)
            for entry in folder.iterdir():
                if entry.name in files or (entry.name in dropped and entry.is_file()):
                    continue
                if entry.is_dir() and not entry.is_symlink():
                    shutil.copytree(entry, staging / entry.name, symlinks=True)
                else:
                    shutil.copy2(entry, staging / entry.name, follow_symlinks=False)
        for name, text in sorted(files.items()):
            (staging / name).write_text(text, encoding="utf-8", newline="\n")
        os.chmod(staging, 0o777 & ~_umask())
        if folder.exists():
            old = Path(tempfile.mkdtemp(prefix=f"{OLD_PREFIX}{folder.name}-", dir=folder.parent))
            os.replace(folder, old)  # replaces the empty placeholder
            os.replace(staging, folder)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(staging, folder)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [folder / name for name in sorted(files)]


def publish_once(folder: Path | str, files: Mapping[str, str], marker: str) -> Path:
    """Write a folder that never changes once complete (an entry of a content-addressed
    cache) so that no process sees part of it: the files go into a staging folder beside
    it, renamed into place whole. When another process published the same entry first,
    its copy stays and this one is discarded (the key says the contents are the same):
    the rename fails when ``folder`` exists, and ``marker`` (a file of ``files``) in it
    says that it is such a copy.

    Returns
    -------
    Path
        ``folder``.
    """
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f"{STAGE_PREFIX}{folder.name}-", dir=folder.parent))
    try:
        for name, text in sorted(files.items()):
            (staging / name).write_text(text, encoding="utf-8", newline="\n")
        os.chmod(staging, 0o777 & ~_umask())
        try:
            os.rename(staging, folder)
        except OSError:
            if not (folder / marker).exists():  # not another process's complete copy
                raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return folder


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def read_input(path: Path | str, what: str, limit_mb: float) -> bytes:
    """The bytes of the input file at ``path``, at most ``limit_mb`` MB.

    A regular file or a pipe (a FIFO, or ``<(command)`` of the shell) is read; a FIFO is
    opened without waiting for a writer, so one that has none reads as empty instead of
    blocking. Anything else (a folder, a device such as ``/dev/zero``, a socket) is refused
    before it is read, and a pipe is read no further than the limit.

    Parameters
    ----------
    path : Path or str
    what : str
        What the file is, for messages ("URDF", "spec", "the trajectory").
    limit_mb : float
        The most that is read (1e6 bytes).

    Raises
    ------
    SpecError
        Naming ``path``: cannot be opened, not a regular file or pipe, or too large.
    """
    source, limit = str(path), int(limit_mb * 1e6)
    too_large = f"is larger than {limit_mb:g} MB, the most ctgen reads of {what}"
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise SpecError(source, "", f"cannot read {what}: {exc.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise SpecError(source, "", f"cannot read {what}: {os.strerror(errno.EISDIR)}")
        if not (stat.S_ISREG(mode) or stat.S_ISFIFO(mode)):
            raise SpecError(source, "", f"cannot read {what}: not a regular file or a pipe")
        if stat.S_ISREG(mode) and os.fstat(fd).st_size > limit:
            raise SpecError(source, "", too_large)
        os.set_blocking(fd, True)
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(int(READ_CHUNK_MB * 1e6), limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise SpecError(source, "", f"cannot read {what}: {exc.strerror}") from None
    finally:
        os.close(fd)
    if size > limit:
        raise SpecError(source, "", too_large)
    return b"".join(chunks)
