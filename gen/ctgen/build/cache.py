"""Build, cache: generated code and compiled programs kept under ``$CTGEN_CACHE`` (default
``~/.cache/ctgen``), keyed by the SHA-256 of everything they depend on.

So validation, simulation and benchmark runs of the same spec generate and compile once.
A cached generation keeps the :class:`~ctgen.codegen.pipeline.GeneratedCode` data beside
the files (``ctgen-generation.json``), so no caller reads the emitted text back.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import casadi
import sympy

from ctgen.codegen.pipeline import (
    MANIFEST,
    GeneratedCode,
    GenerationOptions,
    from_manifest,
    generate,
)
from ctgen.common import progress
from ctgen.common.files import publish_once
from ctgen.common.version import __version__
from ctgen.spec.types import RobotSpec


def cache_dir() -> Path:
    root = os.environ.get("CTGEN_CACHE") or Path.home() / ".cache" / "ctgen"
    return Path(root)


def _framed(h, data: bytes) -> None:
    """Feed ``data`` to the hash with its length first, so that no two different
    sequences of items hash alike ("ab" + "c" is not "a" + "bc")."""
    h.update(len(data).to_bytes(8, "little"))
    h.update(data)


def content_digest(files: list[Path], extra: list[str]) -> str:
    """SHA-256 (shortened) of the files' names and contents and of extra strings: a cache key."""
    h = hashlib.sha256()
    for path in sorted(files):
        _framed(h, path.name.encode())
        _framed(h, path.read_bytes())
    for item in extra:
        _framed(h, item.encode())
    return h.hexdigest()[:20]


def generator_digest() -> str:
    """SHA-256 of the generator's own sources, so a changed generator never reuses old output."""
    package = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")) + sorted((package / "codegen" / "templates").iterdir()):
        _framed(h, str(path.relative_to(package)).encode())
        _framed(h, path.read_bytes())
    return h.hexdigest()


def cached_generation(spec: RobotSpec, options: GenerationOptions = GenerationOptions()) -> tuple[Path, GeneratedCode]:
    """Generate ``spec`` into the cache (once per spec, options and generator sources).

    Returns
    -------
    folder : Path
        Holds ``<robot>.c``, ``<robot>.h`` and ``CMakeLists.txt``.
    code : GeneratedCode
        Its data (without the file texts when it came from the cache).
    """
    h = hashlib.sha256()
    for item in (spec.digest, spec.name, repr(options), __version__, casadi.__version__, sympy.__version__,
                 generator_digest()):
        _framed(h, item.encode())
    key = h.hexdigest()[:20]
    folder = cache_dir() / "generated" / key
    manifest = folder / MANIFEST
    if manifest.exists():
        return folder, from_manifest(json.loads(manifest.read_text()))
    with progress.stage(f"deriving and emitting {spec.name}'s C"):
        code = generate(spec, options)
    publish_once(folder, {**code.files, MANIFEST: json.dumps(code.manifest(), indent=1) + "\n"}, MANIFEST)
    return folder, code
