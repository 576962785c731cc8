"""Common, text: the one gate between input text and emitted text.

Strings that come from an input file or a command line (joint and link names, a URDF's
``<robot name>``, a spec's ``description``, file names, load options) reach the emitted C,
its header, the CMakeLists.txt and error messages only through these functions:

- :func:`c_comment` for text inside a C ``/* ... */`` comment or a CMake ``#`` comment:
  printable ASCII stays, except ``*``, ``/``, ``\\`` and ``?``; every other character
  (those four, control characters, non-ASCII) is written as ``\\xHH``, ``\\uXXXX`` or
  ``\\UXXXXXXXX`` text, so no input can end a comment (``*/``), open a nested one, end a
  line, splice one (backslash-newline) or form a trigraph (``??/`` is a backslash under
  ``gcc -std=c99``). Every backslash in the result starts such an escape, so the original
  is recoverable;
- :func:`identifier_problem` for the robot name, the prefix of every C symbol and CMake
  target: validated, never escaped;
- :func:`frame_name_problem` for a frame name that becomes part of a C function name
  (``<robot>_fk_<frame>``): validated, never escaped;
- :func:`text_problem` for names and descriptions at load time: no control, format
  (bidi overrides) or line-break characters, a bounded length;
- :func:`xml_attribute` for text inside a double-quoted XML attribute value (the MJCF
  of ``ctgen export``, names MuJoCo reads): ``&``, ``<``, ``>``, ``"`` and ``'`` as
  entities, tab, newline and carriage return as character references (a parser would
  otherwise normalise them to spaces), and every character XML 1.0 cannot carry at all
  (other control characters, lone surrogates, U+FFFE, U+FFFF) as ``\\xHH``/``\\uXXXX``
  text as :func:`c_comment` writes it, so no input can end the attribute, open an element
  or make the document malformed;
- :func:`quoted` and :func:`shown` to cite an offending input in a one-line message;
- :func:`toml_string` for a name or description in a TOML spec that ctgen writes, and
  :func:`toml_comment` for text in one of its ``#`` comments (a data file's name): one
  line, every character TOML forbids in a comment (controls but tab, DEL) and every line
  or paragraph separator written as ``\\xHH``/``\\uXXXX`` text, so no input can end the
  comment and start a key or a table.
"""

from __future__ import annotations

import re
import unicodedata

#: Characters written as themselves inside a comment: printable ASCII but the four that
#: can take part in ending a comment (``*/``), splicing a line (``\\``) or a trigraph (``??``).
_COMMENT_SAFE = frozenset(chr(c) for c in range(0x20, 0x7F)) - frozenset("*/\\?")
#: The C99 keywords (and C11's, which a C99 compiler may reserve): never a robot name.
C_KEYWORDS = frozenset({
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum",
    "extern", "float", "for", "goto", "if", "inline", "int", "long", "register", "restrict", "return",
    "short", "signed", "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void",
    "volatile", "while", "_Bool", "_Complex", "_Imaginary", "_Alignas", "_Alignof", "_Atomic",
    "_Generic", "_Noreturn", "_Static_assert", "_Thread_local",
})
#: Target names CMake reserves (policy CMP0037): the robot name is the library's target.
CMAKE_RESERVED = frozenset({"all", "clean", "depend", "edit_cache", "help", "install", "package",
                            "package_source", "preinstall", "rebuild_cache", "test"})
#: Robot names whose symbols would collide with the C runtime's own in the files that
#: include the generated header (runtime_c/robot_binding.c defines robot_fd, robot_ct_pd, ...).
RUNTIME_RESERVED = frozenset({"robot"})
#: Prefixes of CasADi's helpers (casadi_f0, casadi_sq) and of the runtime (ctgen_*, whose
#: macros CTGEN_* a robot named ctgen_robot would redefine as CTGEN_ROBOT_NQ).
RESERVED_PREFIXES = ("casadi", "ctgen")
#: A robot name: lower-case letters, digits and single underscores between them, as
#: CasADi requires of function names (no leading, trailing or double underscore).
ROBOT_NAME = re.compile(r"[a-z][a-z0-9]*(?:_[a-z0-9]+)*")
#: Longest robot name: every C symbol is ``<robot>_<quantity>_...``; C99 guarantees only
#: 31 significant characters of external names (real linkers far more), so keep it short.
ROBOT_NAME_MAX = 40
#: Longest joint, link or parameter name, and longest description (characters): enough
#: for any real robot, short enough that a header comment stays readable.
NAME_MAX = 128
DESCRIPTION_MAX = 1000
#: Unicode categories refused in names and descriptions: control (Cc, NUL and newline
#: among them), format (Cf: bidi overrides such as U+202E, zero-width characters),
#: surrogates (Cs, not encodable) and line or paragraph separators (Zl, Zp).
_REFUSED_CATEGORIES = {"Cc": "a control character", "Cf": "an invisible format character",
                       "Cs": "a lone surrogate", "Zl": "a line separator", "Zp": "a paragraph separator"}


def is_noncharacter(ch: str) -> bool:
    """Whether ``ch`` is one of Unicode's 66 noncharacters (U+FDD0..U+FDEF and the last two
    code points of every plane, U+FFFE, U+FFFF, ...): never for interchange, and XML, hence
    MuJoCo's model, cannot carry them (a joint so named was looked up as -1 and the last
    joint driven instead)."""
    code = ord(ch)
    return 0xFDD0 <= code <= 0xFDEF or (code & 0xFFFE) == 0xFFFE


#: Names that :func:`shown` writes as they are inside a message's field path.
_PLAIN = re.compile(r"[A-Za-z0-9_.:+-]{1,40}")


def c_comment(text: str) -> str:
    """``text`` made safe inside a C block comment or a CMake line comment (module doc)."""
    out = []
    for ch in text:
        code = ord(ch)
        if ch in _COMMENT_SAFE:
            out.append(ch)
        elif code < 0x80:
            out.append(f"\\x{code:02x}")
        elif code <= 0xFFFF:
            out.append(f"\\u{code:04x}")
        else:
            out.append(f"\\U{code:08x}")
    return "".join(out)


#: The entity or character reference of each character that XML attribute text must escape.
_XML_ESCAPES = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&apos;",
                "\t": "&#9;", "\n": "&#10;", "\r": "&#13;"}


def _xml_char(ch: str) -> bool:
    """Whether XML 1.0 can carry ``ch`` at all (its production Char, less what is escaped)."""
    code = ord(ch)
    return (0x20 <= code <= 0xD7FF or 0xE000 <= code <= 0xFFFD or 0x10000 <= code <= 0x10FFFF)


def xml_attribute(text: str) -> str:
    """``text`` made safe inside a double-quoted XML attribute value (module doc)."""
    out = []
    for ch in text:
        if ch in _XML_ESCAPES:
            out.append(_XML_ESCAPES[ch])
        elif _xml_char(ch):
            out.append(ch)
        else:
            out.append(c_comment(ch))
    return "".join(out)


def identifier_problem(name: str) -> str | None:
    """Why ``name`` cannot be a robot name, or None if it can.

    A robot name is a C identifier (letters, digits, underscores, a letter first), in lower
    case, with CasADi's rules for function names (no leading, trailing or doubled
    underscore), not a C keyword, a target name CMake reserves, a name of the C runtime or
    one of RESERVED_PREFIXES, and at most ROBOT_NAME_MAX characters.
    """
    if not isinstance(name, str):
        return f"must be a string, got {type(name).__name__}"
    if not ROBOT_NAME.fullmatch(name):
        return ("must be a lower-case C identifier: a letter, then letters, digits and single "
                f"underscores, not ending in one (like 'planar2' or 'ur5_arm'); {quoted(name)} "
                + _identifier_rule_broken(name))
    if len(name) > ROBOT_NAME_MAX:
        return f"is longer than {ROBOT_NAME_MAX} characters: {quoted(name)}"
    if name in C_KEYWORDS or name in CMAKE_RESERVED or name in RUNTIME_RESERVED or name.startswith(RESERVED_PREFIXES):
        return ("is reserved (a C keyword, a CMake target name, a name of the C runtime or a prefix of "
                f"CasADi's or ctgen's own symbols): {quoted(name)}")
    return None


#: A frame name in a C name (``<robot>_fk_<frame>``): letters (either case), digits and
#: single underscores between them, as CasADi requires inside function names.
FRAME_NAME = re.compile(r"[A-Za-z0-9]+(?:_[A-Za-z0-9]+)*")


def frame_name_problem(name: str) -> str | None:
    """Why ``name`` cannot name a generated frame function (``<robot>_fk_<name>``, ...),
    or None if it can: letters, digits and single underscores between them, at most
    ROBOT_NAME_MAX characters."""
    if not isinstance(name, str):
        return f"must be a string, got {type(name).__name__}"
    if not FRAME_NAME.fullmatch(name):
        return ("cannot be part of a C function name: letters, digits and single underscores "
                f"between them, like 'panda_hand' or 'tool0'; {quoted(name)} " + _identifier_rule_broken(name.lower()))
    if len(name) > ROBOT_NAME_MAX:
        return f"is longer than {ROBOT_NAME_MAX} characters: {quoted(name)}"
    return None


def _identifier_rule_broken(name: str) -> str:
    """Which rule of ROBOT_NAME ``name`` breaks first, for the message."""
    stray = next((ch for ch in name if not ("a" <= ch <= "z" or "0" <= ch <= "9" or ch == "_")), None)
    if not name:
        return "is empty"
    if stray is not None:
        return f"contains {stray!r}" + (" (upper case)" if "A" <= stray <= "Z" else "")
    if not "a" <= name[0] <= "z":
        return "does not start with a letter"
    if name.endswith("_"):
        return "ends in '_'"
    return "has a double underscore"


def text_problem(text, limit: int = NAME_MAX) -> str | None:
    """Why ``text`` cannot be a name (or, with ``limit=DESCRIPTION_MAX``, a description),
    or None if it can: a non-empty string of at most ``limit`` characters without the
    invisible or line-breaking characters of _REFUSED_CATEGORIES and without noncharacters
    (:func:`is_noncharacter`). Any other Unicode is allowed (the emitted C escapes it)."""
    if not isinstance(text, str):
        return f"must be a string, got {type(text).__name__}"
    if len(text) > limit:
        return f"is longer than {limit} characters ({len(text)}): {quoted(text)}"
    for position, ch in enumerate(text):
        kind = "a noncharacter" if is_noncharacter(ch) else _REFUSED_CATEGORIES.get(unicodedata.category(ch))
        if kind:
            return f"contains {kind} (U+{ord(ch):04X}) at position {position}: {quoted(text)}"
    return None


def quoted(text: str, limit: int = 80) -> str:
    """``repr`` of an offending input (one line, control characters escaped), cut to about
    ``limit`` characters for a one-line message."""
    shown_ = repr(text)
    if len(shown_) <= limit:
        return shown_
    keep = limit
    while keep and len(repr(text[:keep])) > limit - 3:
        keep -= 1
    return f"{text[:keep]!r}... ({len(text)} characters)"


def shown(name) -> str:
    """A name as a message's field path shows it (``joint[shoulder]``): itself when it is
    short plain ASCII, else :func:`quoted`, so a message stays one unambiguous line."""
    return name if isinstance(name, str) and _PLAIN.fullmatch(name) else quoted(name)


def one_line(message: str) -> str:
    """A message as exactly one line: control characters (a newline in a file name, say)
    written as ``\\xHH``, so an error is always the one line the contract promises."""
    return "".join(ch if ch.isprintable() or ch == " " else f"\\x{ord(ch):02x}" if ord(ch) < 0x100
                   else f"\\u{ord(ch):04x}" for ch in message)


def toml_comment(text: str) -> str:
    """``text`` made safe after ``#`` in a TOML spec that ctgen writes (module doc)."""
    return one_line(text)


def toml_string(text: str) -> str:
    """``text`` as a TOML basic string, quotes included: backslash, quote and every
    character below U+0020 or in U+007F..U+009F escaped, the rest as it is (for specs
    ctgen writes, ``ctgen identify -o``)."""
    out = []
    for ch in text:
        code = ord(ch)
        if ch in '"\\':
            out.append("\\" + ch)
        elif code < 0x20 or 0x7F <= code <= 0x9F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'
