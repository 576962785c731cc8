"""Fuzzing ``ctgen generate``: mutated built-in specs and a small URDF, drawn by hypothesis.

The contract (docs/contracts.md, "Bad input"), for ANY input spec: ``ctgen generate SPEC -o OUT``
either exits 0 and writes C that compiles under ``-std=c99 -Wall -Wextra -Werror -pedantic``,
or exits 2 with exactly one line on stderr and nothing written (OUT absent, or unchanged when
it existed); never a traceback, another exit status, a hang past CASE_TIME_LIMIT, or a file
left beside OUT (``.ctgen-stage-*``, temporaries) or in the working folder.

Each case runs in a worker process (:class:`Worker`) that imports ctgen once and calls
``ctgen.commands.main`` in-process, its file descriptors 1 and 2 redirected to files, so that
Python and C output alike is captured; a case still running after CASE_TIME_LIMIT seconds
kills the worker (a hard time limit, whatever the hang) and the next case starts a new one.

Runs are seeded (``derandomize=True``): the same cases every time. A failing case does not
stop the run: every failure of a test is listed at its end, with its input and the folder it
is kept in. The default run takes about a minute on two cores. Environment:

- ``CTGEN_FUZZ_EXAMPLES=N``: N examples per test, and puma560 and stanford (seconds each)
  among the mutated built-ins; ``CTGEN_FUZZ_EXAMPLES=1000`` takes about eight minutes;
- ``CTGEN_FUZZ_KNOWN_BUGS=1``: also draw the inputs of the known bugs (AVOID_KNOWN_BUGS);
- ``CTGEN_FUZZ_SHRINK=1``: stop at the first failure and let hypothesis shrink it.

``pytest -s`` prints one summary line per test, for example
``fuzz toml: 70 cases, 23 exit 0, 47 exit 2, 0 other (3 compiled, slowest 1.5 s, ...)``.

Bugs found by the fuzzer are kept at the end as explicit regression cases marked
``xfail(strict=True)``: when one is fixed its test XPASSes, which fails the run as a reminder to
drop the mark (and the matching exclusion of AVOID_KNOWN_BUGS).
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, currently_in_test_context, given, note, settings
from hypothesis import strategies as st

import ctgen.spec

CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
#: The project's promise for generated C (docs/contracts.md, "Files and compilers").
STRICT = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")

#: Examples per test from the environment (the long run), else each test's default.
FUZZ_EXAMPLES = int(os.environ.get("CTGEN_FUZZ_EXAMPLES", "0") or 0)
LONG_RUN = FUZZ_EXAMPLES > 0
#: Refusing a spec is a parse and a few checks; generating planar2 takes about 3 s here
#: and the slowest a mutation can make here (10 planar joints) a few. 20 s is a hang.
CASE_TIME_LIMIT = 20
#: Exit-0 cases compiled per test: compiling is what makes generation slow to test, and the
#: C of one spec differs from its neighbour's only in numbers and comments.
COMPILE_SAMPLE = 3 if not LONG_RUN else 3 + FUZZ_EXAMPLES // 50
#: The built-ins mutated: puma560 and stanford take seconds per generation, long runs only.
TOML_BUILTINS = ("planar2", "egeland3", "egeland3c") + (("puma560", "stanford") if LONG_RUN else ())
#: Most joints a mutation makes in a chain spec that may still be valid (unique names): the
#: derivation grows steeply with the joints (10 planar joints 2 s, 20 joints 30 s).
MAX_VALID_JOINTS = 10
#: Most joints of a duplicated list otherwise (duplicate names, or an explicit model whose
#: matrices keep their size): refused at once, however many.
MAX_JOINTS = 20
#: The known bugs (the xfail regressions at the end) are left out of the drawn inputs, so that
#: the fuzz tests find new ones; CTGEN_FUZZ_KNOWN_BUGS=1 draws them too (to see a fix hold).
#: Byte mutations and the free-form "number" draws are not screened: a long run may still
#: meet a known bug (it fails then, naming it in the traceback or as a hang).
AVOID_KNOWN_BUGS = os.environ.get("CTGEN_FUZZ_KNOWN_BUGS", "") in ("", "0")
#: Largest exponent of a sum in a drawn expression: '(m1 + m2)**64' is valid (within
#: MAX_EXPONENT) but hangs the derivation (test_regression_power_of_sum_*); 16 takes 5-14 s.
MAX_SUM_EXPONENT = 6 if AVOID_KNOWN_BUGS else 64
#: A failing case is shrunk to a minimal one only on request: a hang costs CASE_TIME_LIMIT
#: per step, and a shrink takes hundreds of steps.
SHRINK = os.environ.get("CTGEN_FUZZ_SHRINK", "") not in ("", "0")


def examples(default: int) -> int:
    return FUZZ_EXAMPLES or default


def fuzz_settings(default: int):
    phases = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target] + ([Phase.shrink] if SHRINK else [])
    return settings(
        max_examples=examples(default),
        derandomize=True,
        database=None,
        deadline=None,
        print_blob=False,
        phases=phases,
        suppress_health_check=list(HealthCheck),
    )


# -- the worker: ctgen.commands.main in a process of its own --------------------------------

#: Run by ``python -c``: reads one JSON request per line on stdin ({"argv", "cwd", "stdout",
#: "stderr"}), runs ``ctgen.commands.main(argv)`` in ``cwd`` with fds 1 and 2 sent to the
#: named files, and answers one JSON line ({"status", "traceback", "seconds"}) on the stdout
#: it started with. ``status`` is main's return value or SystemExit's code; ``traceback`` is
#: set when anything else escaped main.
WORKER = r"""
import json, os, resource, sys, time, traceback
if sys.path and sys.path[0] == "":
    del sys.path[0]  # nothing in a case's folder is ever imported
limit = int(sys.argv[1])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
answers = os.fdopen(os.dup(1), "w", buffering=1)
from ctgen import commands
answers.write(json.dumps({"ready": True}) + "\n")
for line in sys.stdin:
    request = json.loads(line)
    os.chdir(request["cwd"])
    sys.stdout.flush(); sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    out = os.open(request["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    err = os.open(request["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    os.dup2(out, 1); os.dup2(err, 2); os.close(out); os.close(err)
    status = crash = None
    start = time.monotonic()
    try:
        status = commands.main(request["argv"])
    except SystemExit as exc:
        status = exc.code
    except BaseException:
        crash = traceback.format_exc()
    seconds = time.monotonic() - start
    sys.stdout.flush(); sys.stderr.flush()
    os.dup2(saved[0], 1); os.dup2(saved[1], 2); os.close(saved[0]); os.close(saved[1])
    if not (status is None or isinstance(status, int)):
        status = repr(status)
    answers.write(json.dumps({"status": status, "traceback": crash, "seconds": seconds}) + "\n")
"""


class Hang(Exception):
    pass


#: Address space of a worker (bytes): a generation needs well under 1 GB; a case that runs
#: away with memory (a loop that appends forever) ends in a MemoryError, not the machine's swap.
WORKER_MEMORY = 3 * 2**30


class Worker:
    """One ``python -c WORKER`` process, started on first use and after a hang."""

    def __init__(self):
        self.process: subprocess.Popen | None = None
        self.buffer = b""
        self.log = None

    def _start(self):
        if self.log is not None:
            self.log.close()
        self.log = tempfile.TemporaryFile()  # noqa: SIM115 (the worker's own stderr, kept while it lives)
        self.process = subprocess.Popen(
            [sys.executable, "-c", WORKER, str(WORKER_MEMORY)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=self.log, env=dict(os.environ), start_new_session=True)
        self.buffer = b""
        self._answer(120)  # the imports

    def _answer(self, timeout: float) -> dict:
        deadline = time.monotonic() + timeout
        fd = self.process.stdout.fileno()
        while b"\n" not in self.buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                self.stop()
                raise Hang(f"still running after {timeout:g} s")
            chunk = os.read(fd, 65536)
            if not chunk:
                code = self.process.wait()
                self.process = None
                self.log.seek(0)
                raise Hang(f"the worker process died (status {code}): {self.log.read()[-3000:].decode(errors='replace')}")
            self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return json.loads(line)

    def run(self, argv: list[str], cwd: Path, stdout: Path, stderr: Path, timeout: float = CASE_TIME_LIMIT) -> dict:
        if self.process is None or self.process.poll() is not None:
            self._start()
        request = {"argv": argv, "cwd": str(cwd), "stdout": str(stdout), "stderr": str(stderr)}
        self.process.stdin.write((json.dumps(request) + "\n").encode())
        self.process.stdin.flush()
        return self._answer(timeout)

    def stop(self):
        if self.process is not None:
            if self.process.poll() is None:
                os.killpg(self.process.pid, signal.SIGKILL)  # the worker's own session
            self.process.wait()
            self.process = None
        if self.log is not None:
            self.log.close()
            self.log = None


@pytest.fixture(scope="module")
def worker():
    w = Worker()
    yield w
    w.stop()


# -- one case: run, check the contract, count -------------------------------------------------


class Tally:
    """Counts of one test's cases, printed as its summary line, and its failures."""

    def __init__(self, label: str):
        self.label = label
        self.counts = Counter()
        self.failures: list[str] = []
        self.slowest = 0.0
        self.slowest_case = ""
        self.long_line = ""

    def run(self, test) -> None:
        """Run the hypothesis ``test``, print the summary, fail on every failure recorded."""
        try:
            test()
        finally:
            print("\n" + self.summary())
            if self.slowest > CASE_TIME_LIMIT / 4:
                print(f"  slowest case ({self.slowest:.1f} s): {self.slowest_case}")
            if self.long_line:
                print(f"  a long refusal: {self.long_line}")
        if self.failures:
            shown = "\n\n".join(self.failures[:5])
            more = f"\n\n... and {len(self.failures) - 5} more" if len(self.failures) > 5 else ""
            pytest.fail(f"{len(self.failures)} of {self.counts['cases']} cases break the contract:\n\n{shown}{more}",
                        pytrace=False)

    def summary(self) -> str:
        c = self.counts
        return (f"fuzz {self.label}: {c['cases']} cases, {c['exit 0']} exit 0, {c['exit 2']} exit 2, "
                f"{c['other']} other ({c['compiled']} compiled, slowest {self.slowest:.1f} s, "
                f"{c['long line']} refusals longer than {LONG_LINE} characters, "
                f"{c['stderr on success']} successes with stderr, {c['failed']} failed)")


def snapshot(folder: Path) -> dict:
    """{relative path: bytes or None for a folder} of everything under ``folder``."""
    out = {}
    for path in sorted(folder.rglob("*")):
        out[str(path.relative_to(folder))] = None if path.is_dir() and not path.is_symlink() else path.read_bytes()
    return out


#: A refusal's line longer than this is counted (not failed): it echoes too much input.
LONG_LINE = 1000
#: Constants in emitted C that call for compiling it whatever the sample: non-finite or
#: near the end of double precision.
SUSPICIOUS_C = re.compile(r"\b(?:inf|nan|INFINITY|NAN|HUGE_VAL)\b|[0-9]e[+]?3[0-9][0-9]\b", re.IGNORECASE)


def compile_c(folder: Path, sources: list[Path]) -> list[str]:
    problems = []
    for source in sources:
        result = subprocess.run([CC, *STRICT, "-I", str(folder), "-c", str(source), "-o", os.devnull],
                                check=False, capture_output=True, text=True, timeout=300)
        if result.returncode != 0:
            problems.append(f"{source.name} does not compile:\n{result.stderr[-3000:]}")
    return problems


def short(data: bytes, limit: int = 4000) -> str:
    text = data.decode("utf-8", "backslashreplace")
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} characters)"


#: The committed C of planar2: an OUT that holds code generated from another spec.
COMMITTED_PLANAR2 = Path(__file__).resolve().parents[1] / "generated" / "planar2"
#: What OUT holds before a case: nothing (absent), a file of the user's, or planar2's C.
PREEXISTING = ("absent", "notes", "planar2")


#: How ``ctgen generate`` prints the per-function sources: one line for all of them.
_SOURCES_LINE = re.compile(r"^(?P<stem>.*)_<quantity>\.c, one per function: (?P<quantities>[\w ]+) \((?P<count>\d+)\)$")


def written_names(stdout: str) -> list[str]:
    """The names of the files ``ctgen generate`` says it wrote: a path per line, except the
    one line that lists the per-function sources ``<r>_<quantity>.c`` by quantity."""
    names = []
    for line in stdout.splitlines():
        sources = _SOURCES_LINE.match(line)
        if sources is None:
            names.append(Path(line).name)
            continue
        quantities = sources.group("quantities").split()
        if len(quantities) != int(sources.group("count")):
            names.append(line)  # a line that contradicts itself: no such file, so a problem below
        names += [f"{Path(sources.group('stem')).name}_{q}.c" for q in quantities]
    return sorted(names)


def run_case(worker: Worker, root: Path, tally: Tally, data: bytes, suffix: str, extra: tuple = (),
             preexisting: str = "absent", time_limit: float = CASE_TIME_LIMIT) -> int:
    """``ctgen generate`` on ``data`` written as ``spec<suffix>``, OUT first made as
    ``preexisting`` says; fail on any breach of the contract. Returns the exit status."""
    case = root / f"case-{tally.counts['cases']:05d}-{hashlib.sha256(data).hexdigest()[:8]}"
    if case.exists():
        shutil.rmtree(case)
    work = case / "work"  # the folder the command sees: spec, OUT and nothing else
    work.mkdir(parents=True)
    spec_path = work / f"spec{suffix}"
    spec_path.write_bytes(data)
    out = work / "out"
    if preexisting == "notes":  # a file of the user's: kept either way
        out.mkdir()
        (out / "notes.txt").write_text("the user's notes\n")
    elif preexisting == "planar2":  # overwritten only by planar2 from the same spec, else refused
        shutil.copytree(COMMITTED_PLANAR2, out)
    before = snapshot(work)
    argv = ["generate", str(spec_path), "-o", str(out), *extra]
    if currently_in_test_context():  # shown with a falsifying example
        note(f"argv: {argv!r}")
        note(f"spec ({len(data)} bytes): {short(data)!r}")
    tally.counts["cases"] += 1
    stdout_file, stderr_file = case / "stdout", case / "stderr"
    problems = []
    try:
        answer = worker.run(argv, work, stdout_file, stderr_file, time_limit)
    except Hang as exc:
        died = "died" in str(exc)
        answer = {"status": "died" if died else "hang", "traceback": None, "seconds": time_limit}
        problems.append(f"{'the worker died' if died else 'hang'}: {exc}")
    status = answer["status"]
    if answer["seconds"] > tally.slowest:
        tally.slowest, tally.slowest_case = answer["seconds"], f"{argv[3:]} on {short(data, 600)!r}"
    stdout = stdout_file.read_text(errors="replace") if stdout_file.exists() else ""
    stderr = stderr_file.read_text(errors="replace") if stderr_file.exists() else ""
    if status in (0, 2):
        tally.counts[f"exit {status}"] += 1
    else:
        tally.counts["other"] += 1
    if answer["traceback"]:
        problems.append("an exception escaped ctgen.commands.main:\n" + answer["traceback"][-6000:])
    elif status not in (0, 2, "hang", "died"):
        problems.append(f"exit status {status!r}")
    if "Traceback (most recent call last)" in stderr:
        problems.append("a traceback on stderr")

    if status == 2:
        lines = stderr.splitlines()
        if len(lines) != 1 or not lines[0].strip() or not stderr.endswith("\n"):
            problems.append(f"stderr is not exactly one line ({len(lines)} lines)")
        elif not lines[0].startswith("ctgen generate: "):
            problems.append("the line does not start with 'ctgen generate: '")
        elif (not lines[0].startswith("ctgen generate: argument ") and str(spec_path) not in lines[0]
              and str(out) not in lines[0]):  # a refusal to overwrite names the output folder
            problems.append("the line does not name the spec file or the output folder")
        if lines and len(lines[0]) > LONG_LINE:
            tally.counts["long line"] += 1
            tally.long_line = lines[0][:300] + f"... ({len(lines[0])} characters)"
        if stdout:
            problems.append(f"stdout not empty on a refusal: {stdout[:500]!r}")
        after = snapshot(work)
        if after != before:
            changed = sorted(set(after) ^ set(before)) or sorted(k for k in after if after[k] != before.get(k))
            problems.append(f"the refusal changed the folder: {changed[:10]}")
    elif status == 0:
        if stderr:
            tally.counts["stderr on success"] += 1
        entries = sorted(p.name for p in work.iterdir())
        if entries != ["out", spec_path.name]:
            problems.append(f"beside OUT after success: {entries}")
        if not out.is_dir():
            problems.append("exit 0 but OUT is not a folder")
        else:
            names = sorted(p.name for p in out.iterdir())
            written = written_names(stdout)
            headers = [n for n in written if n.endswith(".h")]
            hidden = [n for n in names if n.startswith(".")]
            if hidden:
                problems.append(f"hidden files left in OUT: {hidden}")
            untouched = {k for k in before if k.startswith("out/")} - {f"out/{n}" for n in written}
            changed = sorted(k for k in untouched if not (work / k).exists() or (work / k).read_bytes() != before[k])
            if changed:
                problems.append(f"files in OUT that generate did not write changed: {changed}")
            strays = set(names) - set(written) - {k[4:] for k in untouched}
            if strays or any(not (out / n).is_file() for n in written):
                problems.append(f"OUT holds {names}, generate printed {stdout!r}")
            elif len(headers) != 1 or "CMakeLists.txt" not in written:
                problems.append(f"generate did not write one header and a CMakeLists.txt: {written}")
            else:
                robot = headers[0][:-2]
                sources = [out / n for n in written if n == f"{robot}.c" or
                           (n.startswith(f"{robot}_") and n.endswith(".c"))]
                if not sources or len(sources) != len(written) - 2:
                    problems.append(f"generate wrote {written}: sources {[s.name for s in sources]}")
                elif CC and (tally.counts["compiled"] < COMPILE_SAMPLE or any(
                        SUSPICIOUS_C.search(s.read_text(errors="replace")) for s in sources)):
                    tally.counts["compiled"] += 1
                    problems += compile_c(out, sources)
    if problems:
        kept = root.parent / "failures" / case.name
        kept.parent.mkdir(parents=True, exist_ok=True)
        shutil.copytree(case, kept, dirs_exist_ok=True)
        problems.append(f"(the case is kept in {kept}; its stderr: {stderr[-2000:]!r})")
        problems.insert(0, f"argv {argv[1:]!r} on {short(data, 1500)!r}:")
        if SHRINK or not currently_in_test_context():
            raise AssertionError("\n".join(problems))
        # the other cases run on, so that one run finds every bug it can
        tally.failures.append("\n".join(problems))
        tally.counts["failed"] += 1
        return status
    shutil.rmtree(case)
    return status


def fuzz_root(tmp_path_factory, label: str) -> Path:
    return tmp_path_factory.mktemp(f"fuzz-{label}") / "cases"


# -- a tiny TOML writer for the shapes the mutations produce ----------------------------------


class Raw(str):
    """TOML text written as it is (nan, 0x10, a datetime, 2000 nested brackets, ...)."""


def toml_string(text: str) -> str:
    out = ['"']
    for ch in text:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif code < 0x20 or code == 0x7F or 0xD800 <= code <= 0xDFFF:
            out.append(f"\\u{code:04X}")  # NUL, newline, ... and lone surrogates (which TOML refuses)
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def toml_value(value) -> str:
    if isinstance(value, Raw):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)  # 1.0, 1e+308, 5e-324: all TOML floats
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_string(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML for {type(value).__name__}")


def toml_document(doc: dict) -> bytes:
    """One ``key = value`` line per top-level key, tables and arrays of tables inline."""
    return "".join(f"{toml_string(k)} = {toml_value(v)}\n" for k, v in doc.items()).encode("utf-8")


# -- values the mutations put in ---------------------------------------------------------------


def legal_extreme(value) -> bool:
    """A number ctgen accepts (within MIN_MAGNITUDE and MAX_MAGNITUDE) but whose exact value
    makes the derivation of a small arm take minutes: a known bug
    (test_regression_tiny_centre_of_mass, test_regression_axis_with_a_huge_component)."""
    tokens = value.split() if isinstance(value, str) else [value]
    for token in tokens:
        try:
            size = abs(float(token))
        except (TypeError, ValueError, OverflowError):
            continue
        if 1e-300 <= size < 1e-50 or 1e50 < size <= 1e150:
            return True
    return False


def avoid(strategy):
    """``strategy`` without the legal extremes while AVOID_KNOWN_BUGS."""
    return strategy.filter(lambda v: not legal_extreme(v)) if AVOID_KNOWN_BUGS else strategy


HOSTILE_STRINGS = (
    "*/", "a */ int injected; /* b", "x /* y", "line\nbreak", "nul\x00byte", "joint ??/", "??=define x 1",
    "abc\u202edef", "x" * 10_000, "", " ", "\\", "elbow\\", "a\rb", "a\u2028b", "a\u0085b", "zero\u200bwidth",
    "名前", "emoji\U0001f600", "lone\ud800surrogate", "%s%n%x", "${HOME}", "$(touch PWNED)", "`id`", "'", '"',
    "\t", "del\x7f", "\x1b[31mred", "#define M_PI 3", "int", "robot", "casadi_f0", "ctgen_x", "_a", "a__b",
    "A", "1abc", "a" * 40, "a" * 41, "q1", "dq1", "p", "planar2", "pi", "g", "m1", "revolute", "prismatic",
    "x" * 129, "x" * 1001,
)
hostile_strings = st.one_of(
    st.sampled_from(HOSTILE_STRINGS),
    st.text(max_size=20),
    st.tuples(st.sampled_from(HOSTILE_STRINGS), st.sampled_from(HOSTILE_STRINGS)).map("".join),
)

NUMBERS = (
    1e308, -1e308, 1.7976931348623157e308, -1, 0, -0.0, 1e-320, 5e-324, 1e-300, 1e-301, 1e150, 1e151,
    -1e150, 2**63, -(2**63), 2**64, 10**400, 0.1, 1, 2, 1e16, 123456789012345678901234567890,
    Raw("nan"), Raw("inf"), Raw("-inf"), Raw("+nan"), Raw("1" + "0" * 5000), Raw("0x10"), Raw("0o17"),
    Raw("0b101"), Raw("1_000"), Raw("1979-05-27T07:32:00Z"), Raw("07:32:00"), Raw("1979-05-27"),
    "0/0", "1/0", "1e308*10", "nan", "inf", "-inf", "1e-320", "1e400", "-1", "0", "", " ", "1 2", "0x10",
    Raw('"""multi\nline"""'), Raw("'literal ?? */'"),
)
numbers = avoid(st.one_of(
    st.sampled_from(NUMBERS),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(),
))

EXPRESSION_JUNK = (
    "1 +", "a1 a2", "__import__('os').system('touch PWNED')", "lambda: 1", "[1]", "a1.real", "'x'",
    "1 if 1 else 2", "a1 @ a2", "a1 // 2", "a1 % 2", "not a1", "a1 < 2", "f(1)", "sin(1, 2)", "sin(x=1)",
    "log(2)", "abs(-1)", "(", ")", "*", "**", "1e999", "0/0", "1/0", "0**-1", "(-1)**0.5", "sqrt(-1)",
    "exp(1000)", "exp(-1000)", "1e-200*1e-200", "1e200*1e200", "tan(pi/2)", "9**9**9", "2**2**2**2**2",
    "(a1**64)**64", "a1**65", "a1**-65", "(1/3)**5000", "2**4096", "10**300", "10**-300", "a1\x00",
    "-" * 5000 + "1", "(" * 300 + "1" + ")" * 300, "+".join(["a1"] * 600), "*".join(["2"] * 1100),
    "1" * 1001, "pi**pi**pi**pi", "q1", "dq1", "tau1", "ddq1", "p", "True", "None", "...",
)


def expressions(names: list[str]):
    """Arithmetic over ``names`` and numbers: random trees, power towers, powers of sums,
    cancellations and junk."""
    names = sorted(set(names) | {"pi", "q1", "q2", "dq1", "undefined"})
    number_leaves = avoid(st.one_of(
        st.sampled_from(("0", "1", "2", "0.5", "9", "64", "65", "1e308", "1e-320", "1e150", "1e-300",
                         "1e300", "-1", "10**400", "3.0e-5")),
        st.integers(-10**6, 10**6).map(str),
        st.floats(allow_nan=False, allow_infinity=False).map(repr),
    ))
    leaves = st.one_of(st.sampled_from(names), number_leaves)
    # an exponent with a parameter or a joint variable in it is a known bug
    # (test_regression_power_with_a_symbolic_exponent): numbers only while AVOID_KNOWN_BUGS
    tower_exponents = ("9", "2", "10", "1.5", "0.5", "-2") + (() if AVOID_KNOWN_BUGS else tuple(names[:6]))

    def extend(inner):
        exponent = number_leaves if AVOID_KNOWN_BUGS else inner
        return st.one_of(
            st.tuples(inner, st.sampled_from(("+", "-", "*", "/")), inner).map(lambda t: f"({t[0]} {t[1]} {t[2]})"),
            st.tuples(inner, exponent).map(lambda t: f"({t[0]} ** {t[1]})"),
            st.tuples(st.sampled_from(("sin", "cos", "tan", "sqrt", "exp", "log")), inner).map(lambda t: f"{t[0]}({t[1]})"),
            inner.map(lambda s: f"-{s}"),
        )

    trees = st.recursive(leaves, extend, max_leaves=25)
    towers = st.tuples(st.sampled_from(("9", "2", "10", "1.5", "0.5", "-2", *names[:6])),
                       st.lists(st.sampled_from(tower_exponents), min_size=1, max_size=7)).map(
        lambda t: "**".join([t[0], *t[1]]))
    small = st.one_of(st.sampled_from(names), st.sampled_from(("1", "2", "0.5", "pi")),
                      st.sampled_from(names).map(lambda n: f"cos({n})"))
    powers_of_sums = st.tuples(small, small, st.integers(2, MAX_SUM_EXPONENT)).map(lambda t: f"({t[0]} + {t[1]})**{t[2]}")
    cancellations = st.tuples(st.sampled_from(names), st.sampled_from(("/", "**", "*"))).map(
        lambda t: f"1 {t[1]} ({t[0]} - {t[0]})" if t[1] != "*" else f"1e300 * {t[0]} * {t[0]}")
    junk = [j for j in EXPRESSION_JUNK if not (AVOID_KNOWN_BUGS and j == "10**-300")]  # 1e-300, exactly
    return st.one_of(trees, towers, powers_of_sums, cancellations, st.sampled_from(junk))


def nested(depth: int, kind: str) -> Raw:
    """A TOML array (or inline table) ``depth`` deep around a 0."""
    if kind == "list":
        return Raw("[" * depth + "0" + "]" * depth)
    if kind == "table":
        return Raw("{a = " * depth + "0" + "}" * depth)
    return Raw("[{a = " * (depth // 2) + "0" + "}]" * (depth // 2))


def other_values(names: list[str]):
    """A value of any type for any field."""
    return st.one_of(
        numbers,
        st.booleans(),
        hostile_strings,
        expressions(names),
        st.sampled_from(([], [1], [1, 2, 3], [0, 0, 0], [[1, 2, 3]] * 3, ["a1", "a1", "a1"], [True, 1, "x"],
                         {}, {"a": 1}, {"ixx": 1}, [[]], [{}])),
        st.lists(numbers, max_size=4),
        st.dictionaries(st.sampled_from(("a", "alpha", "d", "theta", "xyz", "rpy", "ixx", "x")), numbers, max_size=4),
        st.builds(nested, st.integers(50, 2000), st.sampled_from(("list", "table", "mixed"))),
    )


# -- mutating a TOML document ---------------------------------------------------------------------


def all_paths(doc) -> list[tuple]:
    """The path (keys and indices) of every value under the document's root."""
    out, stack = [], [((), doc)]
    while stack:
        path, value = stack.pop()
        if path:
            out.append(path)
        if isinstance(value, dict) and not isinstance(value, Raw):
            stack.extend((path + (k,), v) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((path + (i,), v) for i, v in enumerate(value))
    return sorted(out, key=repr)


def container(doc, path: tuple):
    for step in path[:-1]:
        doc = doc[step]
    return doc


def names_in(doc: dict) -> list[str]:
    """Parameter and joint names of the document, for expressions."""
    params = doc.get("parameters")
    names = list(params) if isinstance(params, dict) else []
    joints = doc.get("joints")
    if isinstance(joints, list):
        names += [j["name"] for j in joints if isinstance(j, dict) and isinstance(j.get("name"), str)]
    return [n for n in names if isinstance(n, str)]


MUTATIONS = ("delete", "replace", "hostile_text", "rename_key", "add_key", "nest", "expression", "number",
             "many_joints", "tweak", "tweak")
#: Numbers as people write them for an arm: 2 to 5 significant digits, 1e-4 to 1e2 in
#: magnitude (0.4318 m, 9.81 m/s^2, 1.5 kg). A decimal gravity hung the exact base
#: parameters (issue 23); such numbers are drawn in every tweak, so that the class stays gone.
PHYSICAL = st.builds(lambda digits, exponent, negative: float(f"{'-' if negative else ''}{digits}e{exponent}"),
                     st.integers(10, 99999).filter(lambda d: d % 10), st.integers(-8, -1),
                     st.booleans()).filter(lambda x: 1e-4 <= abs(x) <= 100)
#: A gravity vector as written in a spec: standard or local g (2 to 5 digits) along an
#: axis, or a tilted base's components.
PHYSICAL_GRAVITY = st.one_of(
    st.tuples(st.sampled_from((9.8, 9.81, 9.807, 9.8066, 9.80665, 9.78, 9.832, 1.62, 3.71)), st.integers(0, 2),
              st.sampled_from((-1, 1))).map(lambda t: [t[2] * t[0] if i == t[1] else 0 for i in range(3)]),
    st.lists(PHYSICAL, min_size=3, max_size=3),
)
#: Numbers a physical arm might have, and the legal extremes (see legal_extreme).
PLAUSIBLE = avoid(st.one_of(PHYSICAL, st.floats(-10, 10), st.integers(-3, 3),
                            st.sampled_from((0, 0.0, "pi/2", "-pi/2", "2*pi", "0.5*a1", 1e150, -1e150, 1e-300))))
KEYS = ("name", "description", "gravity", "parameters", "joints", "dynamics", "type", "dh", "mdh", "origin",
        "axis", "mass", "com", "inertia", "viscous", "coulomb", "armature", "xyz", "rpy", "a", "alpha", "d",
        "theta", "ixx", "M", "n", "N", "T", "V", "form", "convention", "range", "payload", "Mass")


def mutate_toml(doc: dict, data, kinds: tuple = MUTATIONS) -> str:
    """Apply one mutation of ``kinds`` drawn from ``data`` to ``doc`` in place; return its name."""
    kind = data.draw(st.sampled_from(kinds), label="mutation")
    paths = all_paths(doc)
    if not paths:  # everything deleted already
        kind = "add_key"
    if kind == "delete":
        path = data.draw(st.sampled_from(paths), label="delete")
        del container(doc, path)[path[-1]]
    elif kind in ("replace", "nest", "expression", "number"):
        path = data.draw(st.sampled_from(paths), label="at")
        value = {
            "replace": lambda: other_values(names_in(doc)),
            "nest": lambda: st.builds(nested, st.integers(50, 2000), st.sampled_from(("list", "table", "mixed"))),
            "expression": lambda: expressions(names_in(doc)),
            "number": lambda: numbers,
        }[kind]()
        container(doc, path)[path[-1]] = data.draw(value, label="value")
    elif kind == "hostile_text":
        texts = [p for p in paths if isinstance(p[-1], str) and p[-1] in ("name", "description", "type", "form",
                                                                           "convention")]
        path = data.draw(st.sampled_from(texts or [("description",)]), label="at")
        container(doc, path)[path[-1]] = data.draw(hostile_strings, label="text")
    elif kind in ("rename_key", "add_key"):
        tables = [()] + [p for p in paths if isinstance(container(doc, p)[p[-1]], dict)]
        where = data.draw(st.sampled_from(tables), label="table")
        table = doc if not where else container(doc, where)[where[-1]]
        new = data.draw(st.one_of(st.sampled_from(KEYS), hostile_strings), label="key")
        if kind == "rename_key" and table:
            old = data.draw(st.sampled_from(sorted(table)), label="old key")
            value = table.pop(old)
        else:
            value = data.draw(other_values(names_in(doc)), label="value")
        table[new] = value
    elif kind == "tweak":  # a change that may well keep the spec valid
        tweak_spec(doc, data)
    else:  # many_joints
        joints = doc.get("joints")
        if not isinstance(joints, list) or not joints:
            return kind
        unique = data.draw(st.booleans(), label="unique names")
        explicit = "dynamics" in doc
        limit = MAX_VALID_JOINTS if unique and not explicit else MAX_JOINTS
        count = data.draw(st.integers(len(joints) + 1, max(limit, len(joints) + 1)), label="joints")
        joints[:] = [copy.deepcopy(joints[i % len(joints)]) for i in range(count)]
        if unique:
            for i, joint in enumerate(joints):
                if isinstance(joint, dict):
                    joint["name"] = f"j{i + 1}"
    return kind


def tweak_spec(doc: dict, data):
    joints = doc.get("joints") if isinstance(doc.get("joints"), list) else []
    joints = [j for j in joints if isinstance(j, dict)]
    choice = data.draw(st.sampled_from(("number", "number", "type", "placement", "friction", "inertia", "gravity")),
                       label="tweak")
    if choice == "number" or not joints:
        leaves = [p for p in all_paths(doc)
                  if isinstance(container(doc, p)[p[-1]], (int, float)) and not isinstance(container(doc, p)[p[-1]], bool)]
        if leaves:
            path = data.draw(st.sampled_from(leaves), label="at")
            container(doc, path)[path[-1]] = data.draw(PLAUSIBLE, label="value")
        return
    joint = data.draw(st.sampled_from(joints), label="joint")
    if choice == "type":
        joint["type"] = data.draw(st.sampled_from(("revolute", "prismatic")), label="type")
    elif choice == "placement":  # every joint at once: one placement per spec
        placement = data.draw(st.sampled_from(("dh", "mdh", "origin")), label="placement")
        for j in joints:
            row = j.pop("dh", None) or j.pop("mdh", None)
            if not isinstance(row, dict):
                row = {"a": 0.1, "alpha": 0, "d": 0, "theta": 0}
            j.pop("origin", None), j.pop("axis", None)
            if placement == "origin":
                j["origin"] = {"xyz": [row.get("a", 0), 0, row.get("d", 0)], "rpy": [row.get("alpha", 0), 0, 0]}
                j["axis"] = data.draw(st.lists(PLAUSIBLE, min_size=3, max_size=3), label="axis")
            else:
                j[placement] = row
    elif choice == "friction":
        joint[data.draw(st.sampled_from(("viscous", "coulomb", "armature")), label="key")] = data.draw(PLAUSIBLE, label="value")
    elif choice == "inertia":
        moments = data.draw(st.lists(PLAUSIBLE, min_size=6, max_size=6), label="moments")
        if data.draw(st.booleans(), label="as table"):
            joint["inertia"] = dict(zip(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"), moments))
        else:
            a, b, c, d, e, f = moments
            joint["inertia"] = [[a, d, e], [d, b, f], [e, f, c]]
    else:
        doc["gravity"] = data.draw(st.one_of(PHYSICAL_GRAVITY, st.lists(PLAUSIBLE, min_size=3, max_size=3)),
                                   label="gravity")


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_toml_mutations(worker, tmp_path_factory):
    """Built-in specs with one to four mutations: exit 0 and C that compiles, or exit 2 and one line."""
    root = fuzz_root(tmp_path_factory, "toml")
    tally = Tally("toml")
    parsed = {name: tomllib.loads(ctgen.spec.builtin_text(name).decode()) for name in TOML_BUILTINS}
    for name, doc in parsed.items():  # the writer round-trips every built-in
        assert tomllib.loads(toml_document(doc).decode()) == doc, name

    @fuzz_settings(70)
    @given(data=st.data())
    def case(data):
        name = data.draw(st.sampled_from(TOML_BUILTINS), label="built-in")
        doc = copy.deepcopy(parsed[name])
        # a quarter of the cases only tweak, so that enough of them stay valid and generate
        kinds = ("tweak",) if data.draw(st.integers(0, 3), label="gentle") == 0 else MUTATIONS
        done = [mutate_toml(doc, data, kinds) for _ in range(data.draw(st.integers(1, 4), label="mutations"))]
        extra = data.draw(st.sampled_from(((), (), (), ("--symbolic-params",), ("--name=fuzzed",))), label="options")
        preexisting = data.draw(st.sampled_from(PREEXISTING), label="OUT holds")
        note(f"{name} after {done}")
        run_case(worker, root, tally, toml_document(doc), ".toml", extra, preexisting)

    tally.run(case)


#: The chain built-ins whose numbers the physical-number fuzz rewrites (puma560 and stanford,
#: seconds per generation, in long runs).
PHYSICAL_BUILTINS = ("planar2",) + (("puma560", "stanford") if LONG_RUN else ())


def number_paths(doc: dict) -> list[tuple]:
    """Paths of the numbers of a document (not booleans), the leaves a physical value may take."""
    return [p for p in all_paths(doc)
            if isinstance(container(doc, p)[p[-1]], (int, float)) and not isinstance(container(doc, p)[p[-1]], bool)]


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_physical_number_mutations(worker, tmp_path_factory):
    """Chain built-ins with their numbers written as people write them (a decimal gravity
    vector, masses and lengths of 2 to 5 significant digits): every case generates or is
    refused with one line within CASE_TIME_LIMIT. ``gravity = [0, -9.81, 0]`` hung the exact
    base parameters (issue 23); the other fuzz tests seldom reach a valid spec with such
    numbers, this one always starts from one."""
    root = fuzz_root(tmp_path_factory, "physical")
    tally = Tally("physical")
    parsed = {name: tomllib.loads(ctgen.spec.builtin_text(name).decode()) for name in PHYSICAL_BUILTINS}

    @fuzz_settings(6)
    @given(data=st.data())
    def case(data):
        name = data.draw(st.sampled_from(PHYSICAL_BUILTINS), label="built-in")
        doc = copy.deepcopy(parsed[name])
        doc["gravity"] = data.draw(PHYSICAL_GRAVITY, label="gravity")
        leaves = number_paths(doc)
        for path in data.draw(st.lists(st.sampled_from(leaves), max_size=4, unique=True), label="numbers"):
            container(doc, path)[path[-1]] = data.draw(PHYSICAL, label=repr(path))
        extra = data.draw(st.sampled_from(((), ("--symbolic-params",))), label="options")
        run_case(worker, root, tally, toml_document(doc), ".toml", extra)

    tally.run(case)


# -- raw bytes -------------------------------------------------------------------------------------

INTERESTING_BYTES = (b"[", b"]", b"{", b"}", b'"', b"'", b"\\", b"\n", b"=", b"#", b",", b".", b"\x00", b"\xff",
                     b"\xc3", b"\xe2\x80\xae", b"<", b">", b"&", b"/", b"e", b"9", b"-", b"\r", b" ", b'"""')


def without_comment_lines(text: bytes) -> bytes:
    """The TOML without its whole-line comments, so that most bytes a mutation hits matter."""
    return b"".join(line for line in text.splitlines(keepends=True) if not line.lstrip().startswith(b"#"))


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_byte_mutations(worker, tmp_path_factory):
    """Flipped, inserted, deleted and repeated bytes in the TOML of built-ins and in the URDF."""
    root = fuzz_root(tmp_path_factory, "bytes")
    tally = Tally("bytes")
    sources = {f"{name}.toml": without_comment_lines(ctgen.spec.builtin_text(name))
               for name in ("planar2", "egeland3", "egeland3c")}
    sources["arm.urdf"] = URDF_TEXT.encode()

    @fuzz_settings(90)
    @given(data=st.data())
    def case(data):
        source = data.draw(st.sampled_from(sorted(sources)), label="source")
        text = bytearray(sources[source])
        for _ in range(data.draw(st.integers(1, 6), label="mutations")):
            kind = data.draw(st.sampled_from(("flip", "insert", "delete", "repeat", "set")), label="mutation")
            at = data.draw(st.integers(0, max(len(text) - 1, 0)), label="at")
            if kind == "flip" and text:
                text[at] ^= 1 << data.draw(st.integers(0, 7), label="bit")
            elif kind == "insert":
                text[at:at] = data.draw(st.one_of(st.sampled_from(INTERESTING_BYTES), st.binary(min_size=1, max_size=8)),
                                        label="bytes")
            elif kind == "delete":
                del text[at:at + data.draw(st.integers(1, 40), label="length")]
            elif kind == "repeat":
                length = data.draw(st.integers(1, 200), label="length")
                text[at:at] = text[at:at + length] * data.draw(st.integers(1, 30), label="times")
            elif text:
                text[at] = data.draw(st.integers(0, 255), label="byte")
        run_case(worker, root, tally, bytes(text), Path(source).suffix)

    tally.run(case)


# -- URDF ---------------------------------------------------------------------------------------------

URDF_TEXT = """<?xml version="1.0"?>
<robot name="fuzz_arm">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0 0 0.2" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="fore">
    <inertial><origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="hand">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.5"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0"/><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="2"/><dynamics damping="0.1" friction="0.05"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0 0 0.4" rpy="0 0 0"/><parent link="upper"/><child link="fore"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="30" velocity="3"/>
  </joint>
  <joint name="wrist" type="revolute">
    <origin xyz="0.3 0 0" rpy="1.5707963267948966 0 0"/><parent link="fore"/><child link="hand"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="4"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <origin xyz="0 0 0.1"/><parent link="hand"/><child link="tool"/>
  </joint>
</robot>
"""

BAD_URDF_NUMBERS = (
    "nan", "NaN", "1e999", "-1e999", "inf", "1 2", "", " ", "0x10", "1_000", "-1", "0", "1e-320", "1e308", "1e150",
    "1e151", "1,2,3", "0 0", "0 0 0 0", "1e150 0 0", "0 0 1e-320", "\u0661", "+.5", "5.", ".", "e5", "--1",
    "0 0 0", "1e-300 0 0", "1.7976931348623157e308",
)
URDF_TAGS = ("robot", "link", "joint", "inertial", "origin", "mass", "inertia", "parent", "child", "axis", "limit",
             "dynamics", "visual", "collision", "transmission", "gazebo")


def element_paths(root: ET.Element) -> list[tuple[ET.Element, ET.Element | None]]:
    """(element, its parent) of every element, the root's parent None."""
    out = [(root, None)]
    for parent in root.iter():
        out += [(child, parent) for child in parent]
    return out


def link_names(root: ET.Element) -> list[str]:
    return [link.get("name") for link in root.iter("link") if link.get("name") is not None]


URDF_MUTATIONS = ("delete_attribute", "delete_element", "duplicate", "hostile_name", "rename_link", "bad_number",
                  "cycle", "joint_type", "missing_parent", "add_element", "two_links", "long_chain", "tweak", "tweak")
#: Most fixed links a mutation hangs below the tool: 990 overflow the stack (a known bug,
#: test_regression_urdf_chain_990_links_deep); 400 take 2 s.
MAX_EXTRA_LINKS = 400 if AVOID_KNOWN_BUGS else 1500
#: Plausible URDF numbers, and the legal extremes (see legal_extreme).
URDF_PLAUSIBLE = avoid(st.one_of(
    st.floats(-10, 10).map(repr), st.integers(-3, 3).map(str),
    st.sampled_from(("0", "1.5707963267948966", "3.14159", "1e-300", "1e150", "-1e150"))))


def mutate_urdf(root: ET.Element, data) -> str:
    kind = data.draw(st.sampled_from(URDF_MUTATIONS), label="mutation")
    elements = element_paths(root)
    joints = list(root.iter("joint"))
    with_attributes = [e for e, _ in elements if e.attrib]
    duplicable = [(e, p) for e, p in elements if e.tag in ("link", "joint", "inertial", "mass", "origin", "axis")
                  and p is not None]
    named = [e for e, _ in elements if "name" in e.attrib or "link" in e.attrib]
    numeric = [(e, a) for e, _ in elements for a in sorted(e.attrib)
               if e.tag in ("origin", "mass", "inertia", "axis", "limit", "dynamics")]
    if kind == "delete_attribute" and with_attributes:
        element = data.draw(st.sampled_from(with_attributes), label="element")
        del element.attrib[data.draw(st.sampled_from(sorted(element.attrib)), label="attribute")]
    elif kind == "delete_element" and len(elements) > 1:
        element, parent = data.draw(st.sampled_from(elements[1:]), label="element")
        parent.remove(element)
    elif kind == "duplicate" and duplicable:
        element, parent = data.draw(st.sampled_from(duplicable), label="element")
        twin = copy.deepcopy(element)
        if element.tag in ("link", "joint") and data.draw(st.booleans(), label="rename"):
            twin.set("name", f"{element.get('name')}_twin")
        parent.append(twin)
    elif kind == "hostile_name" and named:
        element = data.draw(st.sampled_from(named), label="element")
        attribute = "name" if "name" in element.attrib else "link"
        element.set(attribute, data.draw(hostile_strings, label="name"))
    elif kind == "rename_link":  # consistently: the link and every reference to it
        links = link_names(root)
        if links:
            old = data.draw(st.sampled_from(links), label="link")
            new = data.draw(hostile_strings, label="name")
            for e in root.iter():
                for attribute in ("name", "link"):
                    if e.get(attribute) == old and (attribute == "link" or e.tag == "link"):
                        e.set(attribute, new)
    elif kind == "bad_number" and numeric:
        element, attribute = data.draw(st.sampled_from(numeric), label="attribute")
        element.set(attribute, data.draw(avoid(st.one_of(
            st.sampled_from(BAD_URDF_NUMBERS), st.floats().map(repr),
            st.lists(st.floats().map(repr), min_size=3, max_size=3).map(" ".join))), label="value"))
    elif kind == "cycle" and joints:  # a child that is an ancestor, or a parent that is a descendant
        joint = data.draw(st.sampled_from(joints), label="joint")
        end = data.draw(st.sampled_from(("child", "parent")), label="end")
        target = data.draw(st.sampled_from(link_names(root) or ["base"]), label="link")
        element = joint.find(end)
        if element is not None:
            element.set("link", target)
    elif kind == "joint_type" and joints:
        joint = data.draw(st.sampled_from(joints), label="joint")
        joint.set("type", data.draw(st.sampled_from(("floating", "planar", "continuous", "prismatic", "fixed",
                                                      "bogus", "", "Revolute")), label="type"))
    elif kind == "missing_parent" and joints:
        joint = data.draw(st.sampled_from(joints), label="joint")
        element = joint.find(data.draw(st.sampled_from(("parent", "child")), label="end"))
        if element is not None:
            element.set("link", "nowhere")
    elif kind == "add_element":
        parent = data.draw(st.sampled_from([e for e, _ in elements]), label="parent")
        child = ET.SubElement(parent, data.draw(st.sampled_from(URDF_TAGS), label="tag"))
        for _ in range(data.draw(st.integers(0, 2), label="attributes")):
            child.set(data.draw(st.sampled_from(("name", "link", "value", "xyz", "type")), label="attribute"),
                      data.draw(avoid(st.one_of(st.sampled_from(BAD_URDF_NUMBERS), hostile_strings)), label="value"))
    elif kind == "two_links":  # the 2-link arm: drop the wrist, the hand and the tool
        for e in list(root):
            if e.get("name") in ("wrist", "hand", "tool", "tool_mount"):
                root.remove(e)
    elif kind == "long_chain":  # fixed links, each with an inertial, below the last link
        leaf = data.draw(st.sampled_from(link_names(root) or ["base"]), label="below")
        for i in range(data.draw(st.integers(1, MAX_EXTRA_LINKS), label="links")):
            link = ET.SubElement(root, "link", name=f"extra{i}")
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "mass", value="0.01")
            ET.SubElement(inertial, "inertia", ixx="1e-5", iyy="1e-5", izz="1e-5")
            joint = ET.SubElement(root, "joint", name=f"extra_mount{i}", type="fixed")
            ET.SubElement(joint, "origin", xyz="0 0 0.01")
            ET.SubElement(joint, "parent", link=leaf)
            ET.SubElement(joint, "child", link=f"extra{i}")
            leaf = f"extra{i}"
    elif kind == "tweak" and numeric:  # a plausible number, or another moving joint type
        if joints and data.draw(st.booleans(), label="joint type"):
            joint = data.draw(st.sampled_from(joints), label="joint")
            joint.set("type", data.draw(st.sampled_from(("revolute", "continuous", "prismatic", "fixed")), label="type"))
        else:
            element, attribute = data.draw(st.sampled_from(numeric), label="attribute")
            count = len(element.get(attribute, "").split()) or 1
            values = data.draw(st.lists(URDF_PLAUSIBLE, min_size=count, max_size=count), label="values")
            element.set(attribute, " ".join(values))
    return kind


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_urdf_mutations(worker, tmp_path_factory):
    """A 3-link URDF with one to four mutations, sometimes with --tip/--base naming a link."""
    root_folder = fuzz_root(tmp_path_factory, "urdf")
    tally = Tally("urdf")

    @fuzz_settings(60)
    @given(data=st.data())
    def case(data):
        robot = ET.fromstring(URDF_TEXT)
        done = [mutate_urdf(robot, data) for _ in range(data.draw(st.integers(1, 4), label="mutations"))]
        links = link_names(robot) + ["nowhere"]
        joint_names = [j.get("name") or "" for j in robot.iter("joint")] + ["nowhere"]
        lock = st.tuples(st.sampled_from(joint_names), st.sampled_from(("0", "0.5", "-1", "1e150", "nan", "x", "")))
        options = st.one_of(
            st.just(()), st.just(()), st.just(()),
            st.just(("--no-friction",)), st.just(("--symbolic-params",)),
            st.sampled_from(links).map(lambda link: (f"--tip={link}",)),
            st.sampled_from(links).map(lambda link: (f"--base={link}",)),
            st.lists(lock, min_size=1, max_size=3).map(lambda locks: (
                "--lock=" + ",".join(f"{name}={value}" for name, value in locks),)),
        )
        selection = data.draw(options, label="options")
        note(f"mutations {done}")
        text = ET.tostring(robot, encoding="unicode").encode("utf-8", "surrogatepass")
        run_case(worker, root_folder, tally, text, ".urdf", selection, data.draw(st.sampled_from(PREEXISTING), label="OUT holds"))

    tally.run(case)


# -- the unmutated inputs: the harness sees a success as one ------------------------------------------


@pytest.mark.skipif(CC is None, reason="needs a C compiler")
def test_unmutated_inputs(worker, tmp_path_factory):
    """The inputs the fuzzers start from generate (through the TOML writer too), and an OUT
    that holds planar2's committed C is overwritten by planar2's own spec only."""
    root = fuzz_root(tmp_path_factory, "plain")
    tally = Tally("plain")
    try:
        for name in ("planar2", "egeland3c"):
            doc = tomllib.loads(ctgen.spec.builtin_text(name).decode())
            assert run_case(worker, root, tally, toml_document(doc), ".toml") == 0
        assert run_case(worker, root, tally, URDF_TEXT.encode(), ".urdf") == 0
        assert tally.counts["compiled"] == 3
        planar2 = ctgen.spec.builtin_text("planar2")
        assert run_case(worker, root, tally, planar2, ".toml", preexisting="planar2") == 0
        assert run_case(worker, root, tally, planar2.replace(b"m1 = 1.0", b"m1 = 1.5"), ".toml",
                        preexisting="planar2") == 2
    finally:
        print("\n" + tally.summary())


# -- regressions: bugs the fuzzer found -------------------------------------------------------------------
#
# Each is the smallest input found for one bug, run like a fuzz case (same checks). An input
# that should generate gets CASE_TIME_LIMIT, like any fuzz case: planar2 generates in about
# 3 s here, and a loaded CI machine once took longer than 4 s over one of them
# (test_regression_power_with_a_symbolic_exponent). An input known to hang gets
# HANG_PROBE_TIME_LIMIT, so that its expected failure is cheap. Three former hangs shared a
# cause: ctgen.dynamics.lagrange.simplified ran sympy's trigsimp on every entry without a
# bound, and exact rationals of extreme doubles (1e-300 is a 1000-bit fraction) or powers
# of sums made that take minutes to hours; its work is bounded now (terms counted before
# expanding, operations, number sizes) and they generate. The one hang left is sympy's
# integrate of an explicit model's potential.

#: How long a known hang runs before it counts as one: its cause runs for minutes, and a short
#: probe keeps the expected failure cheap.
HANG_PROBE_TIME_LIMIT = 4


def builtin_with(name: str, old: str, new: str) -> bytes:
    text = ctgen.spec.builtin_text(name).decode()
    assert text.count(old) >= 1, old
    return text.replace(old, new, 1).encode()


def urdf_with(*replacements: tuple[str, str]) -> bytes:
    text = URDF_TEXT
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text.encode()


def long_urdf_chain(extra_links: int) -> bytes:
    """URDF_TEXT with ``extra_links`` fixed links, each with an inertial, hung below the tool."""
    parts = []
    parent = "tool"
    for i in range(extra_links):
        parts.append(f'<link name="extra{i}"><inertial><mass value="0.01"/>'
                     f'<inertia ixx="1e-5" iyy="1e-5" izz="1e-5"/></inertial></link>'
                     f'<joint name="extra_mount{i}" type="fixed"><origin xyz="0 0 0.01"/>'
                     f'<parent link="{parent}"/><child link="extra{i}"/></joint>\n')
        parent = f"extra{i}"
    return URDF_TEXT.replace("</robot>", "".join(parts) + "</robot>").encode()


#: URDF_TEXT with a kinematic loop: the shoulder hangs the upper arm from the forearm, which
#: the elbow hangs from the upper arm; the base is left alone, the one root.
URDF_LOOP = urdf_with(('<parent link="base"/><child link="upper"/>', '<parent link="fore"/><child link="upper"/>'))


@pytest.fixture
def regression(worker, tmp_path):
    """Run one case; with ``expect``, its failure must say ``expect`` (any other failure is
    raised as a RuntimeError, which the xfail marks, raises=AssertionError, do not accept)."""
    def check(data: bytes, suffix: str, extra: tuple = (), expect: str | None = None) -> int:
        try:
            return run_case(worker, tmp_path / "cases", Tally("regression"), data, suffix, extra,
                            time_limit=HANG_PROBE_TIME_LIMIT if expect == HANG else CASE_TIME_LIMIT)
        except AssertionError as exc:
            if expect is not None and expect not in str(exc):
                raise RuntimeError(f"fails, but not with {expect!r}: {exc}") from None
            raise
    return check


HANG = "hang: still running"
RECURSION = "RecursionError"


def test_regression_power_of_sum_in_a_chain(regression):
    """Once a hang (lagrange.simplified's trigsimp of 68-term entries ran for minutes): its
    work is bounded by TRIGSIMP_MAX_TERMS now, and the spec generates (3.5 s here)."""
    assert regression(builtin_with("planar2", 'mass = "m1"', 'mass = "(m1 + m2)**64"'), ".toml") == 0


def test_regression_power_of_sum_in_an_explicit_model(regression):
    """Once a hang: the same power in an explicit model's gravity made
    dynamics.explicit.potential_from_gravity (sympy's integrate of cos^64) run for minutes;
    its integrands are bounded now (POTENTIAL_MAX_TRIG_POWER, counted), and the spec generates."""
    assert regression(builtin_with("egeland3c", '+ M3*cos(q2 + q3)",\n]', '+ (M3 + cos(q2 + q3))**64",\n]'),
                      ".toml") == 0


def test_regression_power_of_a_longer_sum_in_a_chain(regression):
    """Once a hang (found by review): sympy's expand of (m1 + m2 + a1 + a2)**64, 47905
    terms, ran before the trigsimp bound looked at the result; the bound is counted
    before expanding now (lagrange.expanded_terms)."""
    assert regression(builtin_with("planar2", 'mass = "m1"', 'mass = "(m1 + m2 + a1 + a2)**64"'), ".toml") == 0


def test_regression_tiny_centre_of_mass(regression):
    """Once a hang (a legal 1e-300, 1/10^300 as a fraction, made trigsimp run for minutes;
    98 s seen): bounded by TRIGSIMP_MAX_NUMBER_BITS, it generates (2.8 s here)."""
    assert regression(builtin_with("planar2", "com = [0, 0, 0]", "com = [1e-300, 0, 0]"), ".toml") == 0


def test_regression_axis_with_a_huge_component(regression):
    """Once a hang (lagrange.simplified ran for minutes): trigsimp's work is bounded now
    (TRIGSIMP_MAX_OPS, decimals as fractions) and the spec generates."""
    text = builtin_with("planar2", 'dh = { a = "a1", alpha = 0, d = 0, theta = 0 }',
                        'origin = { xyz = ["a1", 0, 0] }\naxis = [0.1, 1e150, 0.1]').decode()
    text = text.replace('dh = { a = "a2", alpha = 0, d = 0, theta = 0 }', 'origin = { xyz = ["a2", 0, 0] }\naxis = [0, 0, 1]')
    assert regression(text.encode(), ".toml") == 0


def test_regression_power_with_a_symbolic_exponent(regression):
    """Once a TypeError (lower._power called float() on a symbolic exponent): generates."""
    regression(builtin_with("planar2", 'mass = "m1"', 'mass = "m1**a1"'), ".toml")


def test_regression_urdf_cycle_with_tip(regression):
    """Once a hang (--tip below a kinematic loop walked up the loop forever): refused."""
    regression(URDF_LOOP, ".urdf", ("--tip=hand",))


def test_regression_urdf_cycle_with_base(regression):
    """Once a RecursionError (--base inside a kinematic loop): refused."""
    regression(URDF_LOOP, ".urdf", ("--base=upper",))


def test_regression_urdf_chain_1200_links_deep(regression):
    """Once a RecursionError (a chain 1200 links deep): refused, more links than MAX_LINKS."""
    regression(long_urdf_chain(1200), ".urdf")


def test_regression_urdf_chain_990_links_deep(regression):
    """Once a RecursionError in urdf.parse's attached(): now more links than MAX_LINKS, refused."""
    regression(long_urdf_chain(990), ".urdf")


def test_loop_without_chain_options_is_refused(regression):
    """The loop itself is refused (no moving joint below the lone root): only the chain options hang."""
    regression(URDF_LOOP, ".urdf")
