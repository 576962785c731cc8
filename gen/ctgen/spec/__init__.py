"""Spec stage: load and validate a robot description (TOML chain, URDF chain or explicit
dynamics) into a :class:`RobotSpec`; :func:`load` is the one entry point.

Every problem is a :class:`ctgen.common.errors.SpecError` naming the file, the field and
what is wrong.
"""

from __future__ import annotations

import shlex
from importlib import resources
from pathlib import Path

from ctgen.common import files
from ctgen.common.errors import SpecError
from ctgen.spec import payload as payloads
from ctgen.spec import toml, urdf
from ctgen.spec.payload import Payload
from ctgen.spec.types import MAX_SPEC_FILE_MB, ChainSelection, JointSpec, RobotSpec

__all__ = ["ChainSelection", "JointSpec", "Payload", "RobotSpec", "builtin_robots", "builtin_text", "load", "parse"]

#: TOML text of a spec (tests and the Python API build specs from strings).
parse = toml.parse


def builtin_robots() -> list[str]:
    """Names of the specs shipped in ``gen/ctgen/robots/``."""
    folder = resources.files("ctgen.robots")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> bytes:
    """The TOML of a built-in spec, e.g. to start a spec of one's own from it."""
    return (resources.files("ctgen.robots") / f"{name}.toml").read_bytes()


def payload_options(payload: Payload) -> tuple[str, ...]:
    """The command-line options that give ``payload`` (``--payload``, ``--payload-link``),
    quoted for a POSIX shell."""
    out = (f"--payload {payload.option()}",)
    return out + ((f"--payload-link {shlex.quote(payload.link)}",) if payload.link is not None else ())


def load(reference: str, name: str | None = None, selection: ChainSelection | None = None,
         payload: Payload | None = None) -> RobotSpec:
    """Load and validate a spec.

    Parameters
    ----------
    reference : str
        A built-in robot name (``planar2``), a path to a ``.toml`` spec or to a ``.urdf``.
    name : str, optional
        Overrides the spec's ``name`` (the C prefix).
    selection : ChainSelection, optional
        For a URDF: base and tip links, locked joints, friction on or off.
    payload : Payload, optional
        Merged into its body (ctgen.spec.payload), replacing a ``[payload]`` of the spec.

    Raises
    ------
    SpecError
        If nothing can be read there, or the spec is invalid.
    """
    path = Path(reference)
    options = payload_options(payload) if payload is not None else ()
    if path.suffix.lower() == ".urdf":
        robot = urdf.load(reference, selection or ChainSelection(), name)
        return payloads.attach(robot, payload, reference, "--payload", options) if payload is not None else robot
    if selection is not None and selection != ChainSelection():
        raise SpecError(reference, "", "--base, --tip and --lock apply to URDF input only")
    if path.suffix.lower() == ".toml" or path.exists():
        data = files.read_input(path, "spec", MAX_SPEC_FILE_MB)
        return toml.parse(data, reference, name, reference, payload, options)
    if reference in builtin_robots():
        return toml.parse(builtin_text(reference), f"{reference} (built-in)", name, reference, payload, options)
    known = ", ".join(builtin_robots())
    raise SpecError(reference, "", f"no such spec file or built-in robot (built-in: {known})")
