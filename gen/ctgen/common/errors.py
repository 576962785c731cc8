"""Error types shared by every pipeline stage: user-facing input errors."""

from __future__ import annotations

#: The command line's exit statuses (ctgen.commands): bad input, reported as one line.
EXIT_INPUT_ERROR = 2
#: A check, a build or a simulation failed.
EXIT_CHECK_FAILED = 1
#: Ctrl-C: the shell's convention, 128 + SIGINT.
EXIT_INTERRUPTED = 130


class SpecError(Exception):
    """A problem with user input, reported as one line: ``FILE: FIELD: PROBLEM``.

    The command line prints ``str(error)`` on stderr and exits with status 2.

    Parameters
    ----------
    source : str
        The file (or built-in robot name) the problem is in.
    field : str
        Dotted path of the offending field, e.g. ``joints[1].mass``; empty when the
        problem concerns the whole file.
    problem : str
        What is wrong, in a few words.
    """

    def __init__(self, source: str, field: str, problem: str):
        self.source = source
        self.field = field
        self.problem = problem
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {problem}")


class UsageError(Exception):
    """A bad command-line option value; printed as one line, exit status 2."""


class OptionError(UsageError):
    """An option value that cannot be used, as one line naming its field (``law.kp: ...``,
    the fields of ctgen.simulate.options.SimulationOptions).

    The message may name other fields too; the command line writes every field named as
    its flag (ctgen.commands.simulate.as_flags).
    """

    def __init__(self, name: str, problem: str):
        self.field = name
        self.problem = problem
        super().__init__(f"{name}: {problem}")


class SimulationError(Exception):
    """The closed loop could not be completed (the state diverged); exit status 1."""


class ClusterError(Exception):
    """A Dask cluster could not finish a sweep (workers lost again and again); one line,
    exit status 1."""


class BuildError(Exception):
    """The C compiler or the runtime failed; carries the tool's own output."""
