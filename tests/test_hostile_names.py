"""Hostile names: text from an input never becomes code (docs/contracts.md, "Habits").

Every string of CORPUS goes through every place where an input puts text into the generated
files: a TOML spec's description and joint name, the spec's file name, ``--name``, a URDF's
``<robot name>``, joint and link names, and ``--tip``/``--lock`` naming such a link or joint.
Each case is either refused (exit status 2, exactly one line on stderr, nothing written) or
generated; then the C and the header compile without a warning under
``-std=c99 -Wall -Wextra -Werror -pedantic`` (trigraphs on), the object file defines exactly
the symbols the header declares, the text reaches the files only inside comments (the
CMakeLists.txt is its template plus ``#`` lines), the banner's regenerate command, unescaped,
parses back to the same file and options, and ``ctgen simulate`` leaves no file PWNED behind.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import unicodedata
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pytest
from specs import ONE_JOINT, replaced

import ctgen.codegen
import ctgen.spec
from ctgen import commands
from ctgen.commands.options import merged
from ctgen.common import text
from ctgen.common.errors import SpecError

CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
NM = shutil.which("nm")
pytestmark = pytest.mark.skipif(CC is None or NM is None, reason="needs a C compiler and nm")

#: The project's promise for generated C (docs/contracts.md, "Files and compilers"), without
#: the -trigraphs of -std=c99 spelled out, then with it: gcc's GNU modes turn trigraphs off,
#: -std=c99 turns them on.
STRICT = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
FLAG_SETS = (STRICT, (*STRICT, "-trigraphs"))
#: A constructor that runs before main: if it ever compiles, the test's folder gets a file.
PAYLOAD = '#include <stdlib.h>\n__attribute__((constructor)) static void pwn(void){system("touch PWNED");}'
#: Words of the corpus that must never reach the code the compiler sees.
MARKERS = ("PWNED", "pwn", "injected", "casadi_real int", "M_PI 3")


@dataclass(frozen=True)
class Hostile:
    """One string of the corpus.

    clean : a legal joint or link name and description (no control or format character,
        short): generated where a name or a description may be any text.
    urdf_identifier : the robot name ctgen makes of it as a URDF ``<robot name>``, None
        when that must be refused.
    """

    id: str
    text: str
    clean: bool
    urdf_identifier: str | None


CORPUS = (
    Hostile("comment_end", "a */ int injected; /* b", True, "a_int_injected_b"),
    Hostile("comment_start", "x /* y", True, "x_y"),
    Hostile("include_and_constructor", "*/\n" + PAYLOAD + "\n/*", False, None),
    Hostile("constructor_one_line", "*/ " + PAYLOAD.replace("\n", " ") + " /*", True, None),
    Hostile("define", "x\n#define casadi_real int", False, None),
    Hostile("define_one_line", "#define M_PI 3", True, "define_m_pi_3"),
    Hostile("trigraph_backslash", "joint ??/", True, "joint"),
    Hostile("trigraph_hash", "??=define x 1", True, "define_x_1"),
    Hostile("backslash_at_end", "elbow\\", True, "elbow"),
    Hostile("backslash_newline", "elbow\\\n*/ int injected;", False, None),
    Hostile("quotes", "it's a \"quote\"", True, "it_s_a_quote"),
    Hostile("bidi_override", "abc\u202edef", False, None),
    Hostile("bidi_isolate", "abc\u2066def\u2069", False, None),
    Hostile("nul", "a\x00b", False, None),
    Hostile("carriage_return", "a\rb", False, None),
    Hostile("line_separator", "a\u2028b", False, None),
    Hostile("ten_kilobytes", "x" * 10_000, False, None),
    Hostile("non_ascii", "Gelenk ä 関節", True, "gelenk"),
    Hostile("astral", "Arm \U0001F916", True, "arm"),
)

PLACES = ("description", "joint", "file_name", "cli_name",
          "urdf_robot", "urdf_joint", "urdf_link", "urdf_tip", "urdf_lock")


def _fits_a_file_name(value: str) -> bool:
    return "/" not in value and "\x00" not in value and len((value + ".toml").encode()) <= 255


def _expected(place: str, entry: Hostile) -> str:
    """'generated' or 'refused'."""
    if place == "cli_name":
        ok = False  # none of the corpus is a lower-case C identifier
    elif place == "file_name":
        ok = True  # any file name: it reaches the banner escaped
    elif place == "urdf_robot":
        ok = entry.urdf_identifier is not None
    elif place == "urdf_lock":
        # a name holding ',' or '=' is said alone in its --lock, the value after the last '='
        # (unless NAME=0.3 reads as a list of assignments itself, which the corpus has not)
        ok = entry.clean
    else:
        ok = entry.clean
    return "generated" if ok else "refused"


CASES = [pytest.param(place, entry, id=f"{place}-{entry.id}")
         for place in PLACES for entry in CORPUS
         if place != "file_name" or _fits_a_file_name(entry.text)]


# -- writing the inputs ------------------------------------------------------------------


def toml_string(value: str) -> str:
    """A TOML basic string holding ``value`` exactly (control characters escaped)."""
    out = []
    for ch in value:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def xml_attribute(value: str) -> str:
    """An XML attribute value holding ``value`` exactly: markup characters and every
    control character as character references (a raw newline would become a space)."""
    return '"' + "".join(f"&#{ord(ch)};" if ch in "<>&\"'" or unicodedata.category(ch) == "Cc" else ch
                         for ch in value) + '"'


def one_joint_toml(description: str = "one revolute joint", joint: str = "j1") -> str:
    """specs.ONE_JOINT with ``description`` and the joint's name ``joint`` (as TOML strings,
    which quote every '"', so neither can match the other's line)."""
    text = replaced(ONE_JOINT, 'name = "j1"', f"name = {toml_string(joint)}")
    return replaced(text, 'description = "one revolute joint"', f"description = {toml_string(description)}")


def urdf(robot: str = "arm", joint: str = "shoulder", link: str = "tool", second_moving: bool = False) -> str:
    """A base, a link moved by ``joint`` and the link ``link`` mounted on it: fixed, or by a
    second revolute joint ``elbow`` (for --lock)."""
    mount = "revolute" if second_moving else "fixed"
    return f"""<robot name={xml_attribute(robot)}>
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="0 0 0.2"/><mass value="2.0"/>
    <inertia ixx="0.03" iyy="0.03" izz="0.002"/></inertial></link>
  <link name={xml_attribute(link)}><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.001" iyy="0.004" izz="0.004"/></inertial></link>
  <joint name={xml_attribute(joint)} type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <joint name="elbow" type="{mount}"><parent link="upper"/><child link={xml_attribute(link)}/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/></joint>
</robot>
"""


@dataclass(frozen=True)
class Case:
    spec: Path
    options: tuple  # command-line options after SPEC
    tip: str | None = None
    locks: dict | None = None


def make_case(place: str, value: str, folder: Path) -> Case:
    folder.mkdir()
    if place == "description":
        path, content = folder / "arm.toml", one_joint_toml(description=value)
    elif place == "joint":
        path, content = folder / "arm.toml", one_joint_toml(joint=value)
    elif place == "file_name":
        path, content = folder / f"{value}.toml", one_joint_toml()
    elif place == "cli_name":
        path = folder / "arm.toml"
        path.write_text(one_joint_toml(), encoding="utf-8")
        return Case(path, ("--name", value))
    elif place == "urdf_robot":
        path, content = folder / "arm.urdf", urdf(robot=value)
    elif place == "urdf_joint":
        path, content = folder / "arm.urdf", urdf(joint=value)
    elif place == "urdf_link":
        path, content = folder / "arm.urdf", urdf(link=value)
    elif place == "urdf_tip":
        path = folder / "arm.urdf"
        path.write_text(urdf(link=value), encoding="utf-8")
        return Case(path, ("--tip", value), tip=value)
    elif place == "urdf_lock":
        path = folder / "arm.urdf"
        path.write_text(urdf(joint=value, second_moving=True), encoding="utf-8")
        return Case(path, (f"--lock={value}=0.3",), locks={value: 0.3})
    else:
        raise AssertionError(place)
    path.write_text(content, encoding="utf-8")
    return Case(path, ())


# -- reading the outputs -----------------------------------------------------------------

_ESCAPE = re.compile(r"\\x([0-9a-f]{2})|\\u([0-9a-f]{4})|\\U([0-9a-f]{8})")


def unescape(comment: str) -> str:
    """The text c_comment wrote as ``comment`` (every backslash in it starts an escape)."""
    return _ESCAPE.sub(lambda m: chr(int(next(g for g in m.groups() if g), 16)), comment)


def declared_functions(header: str) -> set:
    """Names of the functions the header declares (comments removed first)."""
    code = re.sub(r"/\*.*?\*/", "", header, flags=re.DOTALL)
    return set(re.findall(r"^[A-Za-z][\w \t*]*?\b(\w+)\([^()]*\);$", code, re.MULTILINE))


def defined_symbols(object_files: list) -> dict:
    """{object file name: its defined global symbols}, from one nm call."""
    listing = subprocess.run([NM, "--defined-only", "-g", "--format=posix", "-A", *map(str, object_files)],
                             capture_output=True, text=True, check=True).stdout
    symbols = {Path(f).name: set() for f in object_files}
    for line in listing.splitlines():
        if line.strip():
            where, name = line.split()[:2]
            name = name[1:] if sys.platform == "darwin" else name
            symbols[Path(where.rstrip(":")).name].add(name)
    return symbols


def template_lines(robot: str, sources: list) -> set:
    """The template's lines for ``robot``, with the listed ``sources`` (one per line)."""
    template = (Path(ctgen.codegen.__file__).parent / "templates" / "CMakeLists.txt").read_text(encoding="utf-8")
    listed = "".join(f"\n  {name}" for name in sources)
    return set(template.replace("@sources@", listed).replace("@robot@", robot).replace("@ROBOT@", robot.upper())
               .splitlines())


def run_ctgen(argv: list, capsys) -> tuple[int, str]:
    try:
        status = commands.main([str(a) for a in argv])
    except SystemExit as exc:  # argparse
        status = exc.code
    return status, capsys.readouterr().err


def pwned_files(*folders: Path) -> list:
    """Every file named PWNED under ``folders``. os.walk, not rglob: the build cache is the
    session's, shared with the other xdist worker, whose staging folders come and go while
    this walks (rglob raises FileNotFoundError then, os.walk passes over them)."""
    return [Path(root) / "PWNED" for folder in folders if folder.is_dir()
            for root, _, names in os.walk(folder) if "PWNED" in names]


# -- the corpus --------------------------------------------------------------------------


@pytest.mark.parametrize(("place", "entry"), CASES)
def test_hostile_text_is_refused_or_stays_in_comments(place, entry, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    case = make_case(place, entry.text, tmp_path / "spec")
    out = tmp_path / "out"
    status, err = run_ctgen(["generate", case.spec, *case.options, "-o", out], capsys)
    expected = _expected(place, entry)
    if expected == "refused":
        assert status == 2, err
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err
        assert not out.exists() or not any(out.iterdir())
        return

    assert status == 0, err
    headers = list(out.glob("*.h"))
    assert len(headers) == 1, sorted(out.iterdir())
    robot = headers[0].stem
    if place == "urdf_robot":
        assert robot == entry.urdf_identifier
    header = headers[0].read_text(encoding="utf-8")
    quantities = re.findall(r"X\((\w+)\)", re.search(rf"^#define {robot.upper()}_FUNCTIONS\(X\) (.*)$", header,
                                                    re.MULTILINE).group(1))
    source_names = [f"{robot}_{q}.c" for q in quantities]
    sources = {name: (out / name).read_text(encoding="utf-8") for name in source_names}
    source = sources[source_names[0]]
    cmake = (out / "CMakeLists.txt").read_text(encoding="utf-8")
    assert sorted(p.name for p in out.iterdir()) == sorted(["CMakeLists.txt", *source_names, f"{robot}.h"])

    # the text is there, escaped, in comments (a lock only in the regenerate command)
    if place != "urdf_lock":
        assert entry.text in unescape(header)
    for name, content in ((f"{robot}.h", header), *sources.items(), ("CMakeLists.txt", cmake)):
        assert content.isascii(), name
        assert "??" not in content and "\\\n" not in content, name

    # compiles warning-free, trigraphs on, and what the compiler reads holds none of it
    (out / "include_header.c").write_text(f'#include "{robot}.h"\n', encoding="ascii")
    for k, flags in enumerate(FLAG_SETS):
        # the input's text reaches every source through the same banner: with trigraphs
        # on, the first source and the header stand for all (one compile per file is slow)
        sources = source_names if k == 0 else source_names[:1]
        built = subprocess.run([CC, *flags, "-c", *sources, "include_header.c"], cwd=out,
                               capture_output=True, text=True, check=False)
        assert built.returncode == 0 and not built.stderr, built.stderr[-3000:]
    # every source at once (the preprocessor writes them one after another)
    preprocessed = subprocess.run([CC, "-std=c99", "-trigraphs", "-E", "-P", *source_names], cwd=out,
                                  capture_output=True, text=True, check=True).stdout
    preprocessed = preprocessed.replace(robot, "ROBOT")  # a URDF's robot name may hold a marker
    for marker in MARKERS:
        assert marker not in preprocessed

    # exactly the documented symbols: every function the header declares, nothing else
    declared = declared_functions(header)
    assert {f"{robot}_{q}" for q in quantities} <= declared
    assert all(name.startswith(f"{robot}_") for name in declared)
    defined = list(defined_symbols([out / f"{name[:-2]}.o" for name in source_names]).values())
    assert set().union(*defined) == declared
    assert sum(len(d) for d in defined) == len(declared)  # no symbol in two objects

    # the CMakeLists.txt: the template's lines and '#' comment lines, nothing else
    allowed = template_lines(robot, source_names)
    for line in cmake.splitlines():
        assert line in allowed or (line.startswith("# ") and not line.startswith("#[")), line

    # the regenerate command, unescaped, names the same file with the same options
    for content, prefix in ((header, r" \* "), (source, r" \* "), (cmake, "# ")):
        command = unescape(re.search(rf"^{prefix}Regenerate: (.*)$", content, re.MULTILINE).group(1))
        argv = shlex.split(command)
        assert argv[:2] == ["ctgen", "generate"]
        args = commands.parser().parse_args(argv[1:])
        assert args.spec == case.spec.name and args.name == robot
        assert args.tip == case.tip and merged(args.lock) == (case.locks or {})

    # and running it does nothing but simulate
    status, err = run_ctgen(["simulate", case.spec, *case.options, "--duration", "0.05"], capsys)
    assert status == 0, err
    assert not pwned_files(tmp_path, Path.cwd(), Path(os.environ["CTGEN_CACHE"]))


def test_the_corpus_refuses_and_generates():
    outcomes = [_expected(p.values[0], p.values[1]) for p in CASES]
    assert outcomes.count("refused") > 40 and outcomes.count("generated") > 40


# -- the messages ------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "problem"), [
    ("evil\n", "'evil\\n' contains '\\n'"),
    ("arm_", "'arm_' ends in '_'"),
    ("a__b", "'a__b' has a double underscore"),
    ("_arm", "'_arm' does not start with a letter"),
    ("Arm", "'Arm' contains 'A' (upper case)"),
    ("int", "is reserved"),
    ("casadi_arm", "is reserved"),
    ("ctgen_robot", "is reserved"),
    ("robot", "is reserved"),
    ("test", "is reserved"),
    ("a" * 41, "is longer than 40 characters"),
])
def test_bad_robot_names_are_one_line_naming_the_option(name, problem, tmp_path, capsys):
    out = tmp_path / "out"
    status, err = run_ctgen(["generate", "planar2", "--name", name, "-o", out], capsys)
    assert status == 2 and len(err.splitlines()) == 1 and not out.exists()
    assert err.startswith("ctgen generate: planar2 (built-in): --name: ") and problem in err, err


def test_urdf_robot_names_become_identifiers():
    for given, name in (("Panda (v2)", "panda_v2"), ("Two-Link Arm!", "two_link_arm"), ("__UR5__", "ur5"),
                        ("2link", "r_2link"), ("a___b", "a_b")):
        assert ctgen.spec.urdf.robot_name(given) == name
        assert text.identifier_problem(name) is None
    robot = ctgen.spec.urdf.parse(urdf(robot="Panda (v2)").encode(), "arm.urdf")
    assert robot.name == "panda_v2" and robot.description.startswith("Panda (v2) from arm.urdf")


@pytest.mark.parametrize(("change", "message"), [
    (("name=\"shoulder\"", "name=\"elbow\""), "arm.urdf: joint[elbow]: two <joint> elements are named 'elbow'"),
    (("<link name=\"upper\">", "<link name=\"base\">"), "arm.urdf: link[base]: two <link> elements are named 'base'"),
    (("<joint name=\"shoulder\"", "<joint"), "arm.urdf: joint: <joint> number 1 (in file order) has no name"),
    (("<link name=\"base\"/>", "<link/>"), "arm.urdf: link: <link> number 1 (in file order) has no name"),
    (("<parent link=\"base\"/>", "<parent/>"), "arm.urdf: joint[shoulder]: needs a <parent link>"),
    (("<robot name=\"arm\">", "<robot name=\"関節\">"), "arm.urdf: robot@name: '関節' as a C identifier is ''"),
    (("<robot name=\"arm\">", "<robot>"), "arm.urdf: robot@name: missing; give the <robot> a name"),
])
def test_urdf_names_must_be_present_and_unique(change, message):
    document = urdf()
    assert change[0] in document
    with pytest.raises(SpecError) as caught:
        ctgen.spec.urdf.parse(document.replace(*change, 1).encode(), "arm.urdf")
    assert str(caught.value).startswith(message), str(caught.value)


@pytest.mark.parametrize("name", ["q1", "q2", "dq1", "ddq3", "tau12", "q", "dq", "qr", "dqr", "ddqr", "kp", "kv",
                                  "ki", "z", "u", "qdd", "ddq", "tau", "p", "pc", "mc_scale", "nc_scale", "int",
                                  "while", "pi"])
def test_reserved_parameter_names(name):
    spec_text = one_joint_toml().replace("\n[[joints]]", f"\n[parameters]\n{name} = 0.5\n\n[[joints]]", 1)
    with pytest.raises(SpecError) as caught:
        ctgen.spec.parse(spec_text.encode(), "arm.toml")
    message = str(caught.value)
    assert message.startswith(f"arm.toml: parameters.{name}: ") and "\n" not in message, message


def test_parameter_names_that_are_not_identifiers_are_cited_on_one_line():
    spec_text = one_joint_toml().replace("\n[[joints]]", '\n[parameters]\n"a\\nb */" = 0.5\n\n[[joints]]', 1)
    with pytest.raises(SpecError, match=r"^arm.toml: parameters.'a\\nb \*/': parameter names must be"):
        ctgen.spec.parse(spec_text.encode(), "arm.toml")


def test_explicit_specs_check_joint_names_too():
    spec_text = ctgen.spec.builtin_text("egeland3").decode().replace('name = "q1"', 'name = "q\\u202e1"', 1)
    with pytest.raises(SpecError, match=r"joints\[0\]\.name: contains an invisible format character \(U\+202E\)"):
        ctgen.spec.parse(spec_text.encode(), "egeland3.toml")


# -- the gate itself ---------------------------------------------------------------------


def test_c_comment_leaves_plain_text_and_escapes_everything_else():
    assert text.c_comment("Two-link planar arm (Lewis et al., Example 2.2-2)") == (
        "Two-link planar arm (Lewis et al., Example 2.2-2)")
    assert text.c_comment("a*/b ??/\\ é 関 \U0001F916\n") == "a\\x2a\\x2fb \\x3f\\x3f\\x2f\\x5c \\u00e9 \\u95a2 \\U0001f916\\x0a"
    every = "".join(chr(c) for c in range(0x110000) if not 0xD800 <= c <= 0xDFFF)
    escaped = text.c_comment(every)
    assert unescape(escaped) == every
    assert set(escaped) <= set(map(chr, range(0x20, 0x7F))) - set("*/?")
    # every backslash starts an escape, so none can splice a line or be a trigraph's result
    assert not re.search(r"\\(?!x[0-9a-f]{2}|u[0-9a-f]{4}|U[0-9a-f]{8})", escaped)


def test_xml_attribute_keeps_any_text_inside_its_attribute():
    """Every Unicode character: the escaped text is one well-formed attribute whose value,
    as an XML parser reads it, is the input, with the characters XML cannot carry at all
    written as c_comment's escapes."""
    every = "".join(chr(c) for c in range(0x110000) if not 0xD800 <= c <= 0xDFFF)
    value = ET.fromstring(f'<a b="{text.xml_attribute(every)}"/>').get("b")
    legal = {"\t", "\n", "\r"} | {ch for ch in every if text._xml_char(ch)}
    assert value == "".join(ch if ch in legal else text.c_comment(ch) for ch in every)
    assert text.xml_attribute('x"/><injected/>&amp;') == "x&quot;/&gt;&lt;injected/&gt;&amp;amp;"


def test_quoted_is_one_short_line():
    assert text.quoted("abc") == "'abc'"
    long = text.quoted("x\n" * 5000)
    assert len(long) < 120 and "\n" not in long and long.endswith("(10000 characters)")
    assert text.shown("panda_joint1") == "panda_joint1" and text.shown("a b") == "'a b'"
