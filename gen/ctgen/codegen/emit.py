"""Codegen, emit: one C source per function, the documented header and the CMakeLists.txt of a function set.

CasADi generates the function bodies, one file ``<r>_<quantity>.c`` per function, so a
build compiles them in parallel, recompiles only what changed and a firmware links only
what it calls (each file's CasADi helpers are static, prefixed ``<r>_<quantity>_``). This
stage adds the provenance banner, makes the code warning-free under -Wall -Wextra
-pedantic (CasADi leaves work arguments unused), and writes the one header ``<r>.h``
that every source includes: it defines ``<R>_NQ`` and ``<R>_NP``, documents every
function's ports and work sizes, and the X-macros ``<R>_FUNCTIONS`` and
``<R>_CONTROLLERS``. CasADi's configuration functions (``<r>_casadi_version``,
``<r>_casadi_int_size``, ``<r>_casadi_real_size``) live in the first function's file.
Nothing is written here: :mod:`ctgen.common.files` writes the texts atomically.

Text from the input (the description, joint and parameter names, the spec's file name,
the regenerate command with its URDF options) reaches a C or CMake comment only through
:func:`ctgen.common.text.c_comment`; the robot name, the one input that becomes code (the
prefix of every symbol and macro, the CMake target), is checked by
:func:`ctgen.common.text.identifier_problem` before anything is emitted.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import sympy

from ctgen.codegen.laws import controller_list_macro
from ctgen.codegen.ports import GeneratedFunction, operation_count
from ctgen.common.errors import SpecError
from ctgen.common.text import c_comment, identifier_problem
from ctgen.common.version import __version__
from ctgen.spec.types import RobotSpec

# CasADi's function bodies take (arg, res, iw, w, mem) whether or not they use them.
_BODY = re.compile(
    r"^(static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, "
    r"casadi_int\* iw, casadi_real\* w, int mem\) \{)$",
    re.MULTILINE,
)
# CasADi reads every entry of an input as "arg[i]? arg[i][j] : 0" (a null input reads as zeros).
_INPUT_READ = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
# CasADi's block of prefixed internal names, where the zeros array's name joins them.
_PREFIXED_F0 = "#define casadi_f0 CASADI_PREFIX(f0)\n"
_RELEASE = re.compile(r"^(CASADI_SYMBOL_EXPORT void \w+_release\(int mem\) \{)$", re.MULTILINE)
# CasADi's auxiliary functions (casadi_sq, ...) are file-local but emitted without static.
_AUXILIARY = re.compile(r"^((?:casadi_real|casadi_int|void|int) casadi_\w+\()", re.MULTILINE)
_MATH_INCLUDE = "#include <math.h>\n"
# CasADi writes real constants as %.16e ("9.8000000000000007e+00") or, when integral,
# with a bare point ("2."); both are double literals.
_REAL_LITERAL = re.compile(r"(?<![\w.])(\d+\.\d*(?:e[+-]?\d+)?)(?![\w.])")
# Statements inside CasADi's function bodies are indented; comments and declarations
# at file level are not.
_BODY_LINE = re.compile(r"^  .*$", re.MULTILINE)
# The C99 <math.h> functions CasADi's code generator can call; each has an f-suffixed
# float version.
_MATH_FUNCTIONS = ("acos", "acosh", "asin", "asinh", "atan", "atan2", "atanh", "ceil", "copysign",
                   "cos", "cosh", "erf", "exp", "expm1", "fabs", "floor", "fmax", "fmin", "fmod",
                   "hypot", "log", "log10", "log1p", "pow", "sin", "sinh", "sqrt", "tan", "tanh")
_MATH_CALL = re.compile(rf"(?<![\w.])({'|'.join(_MATH_FUNCTIONS)})\(")
_REAL_DEFAULT = "#ifndef casadi_real\n#define casadi_real double\n#endif\n"
# CasADi's per-file configuration functions (<file>_casadi_version, ..._int_size,
# ..._real_size): definitions in the C, declarations in the header.
_CONFIGURATION = re.compile(r"^/\* Configuration this file was compiled with \*/\n(?:.*\n)*?"
                            r"CASADI_SYMBOL_EXPORT int \w+_casadi_real_size\(void\).*\n", re.MULTILINE)
_CONFIGURATION_DECLARATIONS = re.compile(r"^(?:void|int) \w+_casadi_(?:version|int_size|real_size)\(.*\);\n",
                                         re.MULTILINE)
# The declarations of CasADi's header: after its casadi_int default, before extern "C" closes.
_DECLARATIONS = re.compile(r"#ifndef casadi_int\n#define casadi_int long long int\n#endif\n\n(.*?)"
                           r"#ifdef __cplusplus\n\} /\* extern \"C\" \*/", re.DOTALL)
_HEADER_OPEN = ('#ifdef __cplusplus\nextern "C" {\n#endif\n\n' + _REAL_DEFAULT
                + "\n#ifndef casadi_int\n#define casadi_int long long int\n#endif\n\n")
_HEADER_CLOSE = '#ifdef __cplusplus\n} /* extern "C" */\n#endif\n'


@dataclass(frozen=True)
class EmittedSources:
    """The text of the generated files, by file name, and each function's work sizes.

    Attributes
    ----------
    files : dict of str to str
        ``<r>_<quantity>.c`` for every function, ``<r>.h`` and ``CMakeLists.txt``.
    work : dict of str to dict
        ``{quantity: {"arg": .., "res": .., "iw": .., "w": ..}}``, CasADi's ``_SZ_*``.
    """

    files: dict
    work: dict


def banner_source(spec: RobotSpec) -> str:
    """How the banner names the spec: its file name, or ``<name> (built-in)``, through
    c_comment (it comes from the input)."""
    return c_comment(Path(spec.source).name)


def banner_lines(spec: RobotSpec, regenerate: str) -> list[str]:
    """The provenance lines: tool versions, spec digest and how to regenerate; no
    timestamp. The file name and the command come from the input: c_comment'ed."""
    return [
        (f"Generated by ctgen {__version__} (CasADi {ca.__version__}, sympy {sympy.__version__})"
         " from the robot spec below. Do not edit."),
        f"Spec: {banner_source(spec)}, sha256 {c_comment(spec.digest)}",
        f"Regenerate: {c_comment(regenerate)}",
    ]


def banner(spec: RobotSpec, regenerate: str) -> str:
    """:func:`banner_lines` as the C comment that opens every generated C file."""
    first, *rest = banner_lines(spec, regenerate)
    return f"/* {first}\n" + "".join(f" * {line}\n" for line in rest) + " */\n"


def source_name(robot: str, quantity: str) -> str:
    """The C file of one function: ``<r>_<quantity>.c``."""
    return f"{robot}_{quantity}.c"


def casadi_source(function: GeneratedFunction, robot: str) -> tuple[str, str]:
    """CasADi's C file and header for one function, as text. The file's own name is the
    prefix CasADi gives its helpers (``<r>_<quantity>_f0``): static, and distinct from
    every other file's."""
    stem = source_name(robot, function.quantity)[:-2]
    with tempfile.TemporaryDirectory() as tmp:
        generator = ca.CodeGenerator(f"{stem}.c", {"with_header": True})
        generator.add(function.function)
        generator.generate(tmp + "/")
        return (Path(tmp) / f"{stem}.c").read_text(), (Path(tmp) / f"{stem}.h").read_text()


def configuration_once(c_text: str, robot: str, quantity: str, first: bool) -> str:
    """CasADi's configuration functions once per robot: renamed ``<r>_casadi_*`` in the
    first function's file, dropped from the others (the same three in every file would
    collide at link time)."""
    if not first:
        return _CONFIGURATION.sub("", c_text, count=1)
    return c_text.replace(f"{robot}_{quantity}_casadi_", f"{robot}_casadi_")


def casadi_declarations(h_text: str) -> str:
    """The declarations and ``_SZ_*`` macros of one function's CasADi header, without the
    configuration functions."""
    return _CONFIGURATION_DECLARATIONS.sub("", _DECLARATIONS.search(h_text).group(1))


def configuration_declarations(robot: str) -> str:
    return (f"void {robot}_casadi_version(int* major, int* minor, int* patch);\n"
            f"int {robot}_casadi_int_size(void);\nint {robot}_casadi_real_size(void);\n")


def input_tests_once(c_text: str) -> str:
    """CasADi's test of an input for null at every entry it reads, ``arg[i]? arg[i][j] : 0``,
    made once per input: ``in<i> = arg[i] ? arg[i] : casadi_input_zeros`` at the top of
    the body, then plain loads ``in<i>[j]``; a null input still reads as zeros, from a
    static const array as long as the longest input read.

    Why: each test is a branch, and the branches cut the body into blocks across which gcc
    no longer merges sin x and cos x into one sincos call (UR5 M: 4 sin, 4 cos and 1
    sincos against 5 sincos; ``objdump -dr`` of the object) and keeps more work in the
    loads (planar2 ct_pd: 150 x86 instructions against the hand-written law's 95).
    """
    reads = _INPUT_READ.findall(c_text)
    if not reads:
        return c_text
    length = max(int(j) for _, j in reads) + 1
    pieces = _BODY.split(c_text)  # text, body line, body and what follows, body line, ...
    for k in range(2, len(pieces), 2):
        body, end, rest = pieces[k].partition("\n}\n")
        inputs = sorted({int(i) for i, _ in _INPUT_READ.findall(body)})
        pointers = "".join(f"\n  const casadi_real* in{i} = arg[{i}] ? arg[{i}] : casadi_input_zeros;"
                           for i in inputs)
        pieces[k] = pointers + _INPUT_READ.sub(r"in\1[\2]", body) + end + rest
    pieces[0] += f"static const casadi_real casadi_input_zeros[{length}] = {{0}};\n\n"
    c_text = "".join(pieces)
    return c_text.replace(_PREFIXED_F0, _PREFIXED_F0 + "#define casadi_input_zeros CASADI_PREFIX(input_zeros)\n", 1)


def silence_unused_arguments(c_text: str) -> str:
    """Mark CasADi's unused work arguments as used, so -Wextra -Werror accepts the file."""
    c_text = _BODY.sub(r"\1\n  (void)arg; (void)res; (void)iw; (void)w; (void)mem;", c_text)
    return _RELEASE.sub(r"\1\n  (void)mem;", c_text)


def tighten_linkage(c_text: str, robot: str) -> str:
    """Include the file's own header, so the compiler checks every definition against its
    declaration (and -Wmissing-prototypes holds), and make CasADi's helpers static."""
    c_text = c_text.replace(_MATH_INCLUDE, f'{_MATH_INCLUDE}#include "{robot}.h"\n', 1)
    return make_helpers_static(c_text)


def make_helpers_static(c_text: str) -> str:
    """CasADi's auxiliary functions (casadi_sq, ...) with internal linkage."""
    return _AUXILIARY.sub(r"static \1", c_text)


def precision_macros(robot: str, used: list) -> str:
    """``<R>_SIN`` etc.: sinf when casadi_real is spelled ``float``, sin otherwise.

    The preprocessor pastes the spelling of casadi_real onto a name that is defined only
    for ``float``. <tgmath.h> would choose too, but newlib's (Cortex-M) does not compile
    under -std=c99 -pedantic.
    """
    upper = robot.upper()
    flt = "".join(f"#define {upper}_{name.upper()} {name}f\n" for name in used)
    dbl = "".join(f"#define {upper}_{name.upper()} {name}\n" for name in used)
    return (
        "/* ctgen: math in the precision of casadi_real (float or double), so that a float\n"
        "   build calls sinf() and no value passes through double. */\n"
        f"#define {upper}_REAL_IS_FLOAT_float 1\n"
        f"#define {upper}_REAL_IS_FLOAT_(t) {upper}_REAL_IS_FLOAT_##t\n"
        f"#define {upper}_REAL_IS_FLOAT(t) {upper}_REAL_IS_FLOAT_(t)\n"
        f"#if {upper}_REAL_IS_FLOAT(casadi_real)\n{flt}#else\n{dbl}#endif\n"
    )


def precision_generic(c_text: str, robot: str) -> str:
    """Make the bodies compute in casadi_real's own precision: every math call through
    :func:`precision_macros` and every real literal cast to casadi_real. In double
    nothing changes; in float (-Dcasadi_real=float) no implicit double-to-float
    conversion is left, so -Wconversion -Wdouble-promotion hold."""
    used = sorted({m.group(1) for line in _BODY_LINE.findall(c_text) for m in _MATH_CALL.finditer(line)})
    upper = robot.upper()

    def fix(line):
        line = _REAL_LITERAL.sub(r"((casadi_real)\1)", line.group(0))
        return _MATH_CALL.sub(lambda m: f"{upper}_{m.group(1).upper()}(", line)

    c_text = _BODY_LINE.sub(fix, c_text)
    return c_text.replace(_REAL_DEFAULT, _REAL_DEFAULT + "\n" + precision_macros(robot, used), 1)


def _port_line(direction: str, index: int, port, width: int) -> str:
    shape = f"[{port.rows}]" if port.cols == 1 else f"[{port.rows}x{port.cols}]"
    return f" *   {direction} {index:<2} {port.name:<{width}} {shape:<8} {port.doc}\n"


def work_sizes(casadi_header: str, name: str) -> dict:
    """The generated code's own work sizes, from CasADi's ``<f>_SZ_*`` macros."""
    return {
        key.lower(): int(value)
        for key, value in re.findall(rf"^#define {name}_SZ_(ARG|RES|IW|W) (\d+)$", casadi_header, re.MULTILINE)
    }


def function_doc(f: GeneratedFunction, sizes: dict) -> str:
    """The comment block that precedes one function's declarations in the header."""
    fn = f.function
    lines = [f"/* {fn.name()}: {f.doc}\n"]
    width = max(7, *(len(p.name) for p in (*f.inputs, *f.outputs)))  # the names' column
    lines += [_port_line("in ", i, p, width) for i, p in enumerate(f.inputs)]
    lines += [_port_line("out", i, p, width) for i, p in enumerate(f.outputs)]
    lines.append(
        f" *   work: sz_arg {sizes['arg']}, sz_res {sizes['res']}, sz_iw {sizes['iw']}, "
        f"sz_w {sizes['w']}; {operation_count(fn)} SX instructions\n */\n"
    )
    return "".join(lines)


def _number(value: float) -> str:
    """Round-trip formatting of a double for C source."""
    text = repr(float(value))
    return text if any(c in text for c in ".en") else text + ".0"


def _joint_line(index: int, joint) -> str:
    unit, effort_unit = ("rad", "N m") if joint.type == "revolute" else ("m", "N")
    line = f" *   {index + 1}  {c_comment(joint.name)} ({c_comment(joint.type)})"
    if joint.lower is not None and joint.upper is not None:
        line += f", {_number(joint.lower)} to {_number(joint.upper)} {unit}"
    if joint.effort is not None:
        line += f", effort {_number(joint.effort)} {effort_unit}"
    return line


def limit_macros(spec: RobotSpec) -> str:
    """``<R>_Q_LOWER``, ``<R>_Q_UPPER`` and ``<R>_EFFORT`` initialisers, where every joint has one."""
    upper = spec.name.upper()
    text = ""
    for macro, attribute in (("Q_LOWER", "lower"), ("Q_UPPER", "upper"), ("EFFORT", "effort")):
        values = [getattr(j, attribute) for j in spec.joints]
        if all(v is not None for v in values):
            text += f"#define {upper}_{macro} {{{', '.join(_number(v) for v in values)}}}\n"
    return text


def header_preamble(spec: RobotSpec, parameters: tuple) -> str:
    """The robot's comment (joints, convention, parameters) and its macros ``<R>_NQ``,
    ``<R>_NP``, the joint limits and ``<R>_P_NOMINAL``; ``parameters`` are the entries of
    p as (name, nominal value), empty when the numbers are compiled in."""
    upper = spec.name.upper()
    joints = "\n".join(_joint_line(i, j) for i, j in enumerate(spec.joints))
    values = dict(parameters)
    parameter_names = tuple(name for name, _ in parameters)
    text = (
        f"/* Robot {spec.name}: {c_comment(spec.description)}\n"
        f" * Joints ({spec.nq}), in the order of every vector below:\n{joints}\n"
        " * Convention: M(q) qdd + N(q, dq) = tau with N = V + F + G (Coriolis/centrifugal,\n"
        " * friction, gravity). Matrices are dense and column-major. All functions use CasADi's\n"
        " * calling convention: f(arg, res, iw, w, mem) with caller-owned work vectors of the\n"
        " * sizes given by f_work() or the f_SZ_* macros; no dynamic allocation, no global state.\n"
    )
    if parameter_names:
        text += " * Runtime parameters p (last input of every function), nominal values:\n"
        text += "".join(
            f" *   p[{i}]  {c_comment(name)} = {_number(values[name])}\n" for i, name in enumerate(parameter_names)
        )
    elif not spec.parameters:
        text += " * No named parameters: every number is compiled in.\n"
    else:
        text += " * Parameters compiled in: " + ", ".join(
            f"{c_comment(k)} = {_number(v)}" for k, v in spec.parameters
        ) + "\n"
    text += " */\n"
    text += f"#define {upper}_NQ {spec.nq}\n#define {upper}_NP {len(parameter_names)}\n"
    text += limit_macros(spec)
    if parameter_names:
        # cast like every literal of the bodies (precision_generic): an initialiser of a
        # float p, -Wconversion clean, where casadi_real is float
        nominal = ", ".join(f"((casadi_real){_number(values[name])})" for name in parameter_names)
        text += f"#define {upper}_P_NOMINAL {{{nominal}}}\n"
    return text + "\n"


def document_header(declarations: dict, functions: list[GeneratedFunction], robot: str) -> str:
    """The C declarations of every function (CasADi's, ``declarations[quantity]``), each
    after its doc block, inside extern "C"."""
    body = "".join(function_doc(f, work_sizes(declarations[f.quantity], f.function.name()))
                   + declarations[f.quantity] for f in functions)
    return _HEADER_OPEN + body + configuration_declarations(robot) + _HEADER_CLOSE


def function_list_macro(robot: str, functions: list[GeneratedFunction]) -> str:
    """``#define <R>_FUNCTIONS(X) X(M) X(N) ...``: every function's quantity, in header
    order, as an X-macro, so C code can visit all of them (the test harnesses do)."""
    quantities = " ".join(f"X({f.quantity})" for f in functions)
    return (f"/* Every function above as X(quantity), <r>_<quantity> being its C name. */\n"
            f"#define {robot.upper()}_FUNCTIONS(X) {quantities}\n")


def cmake_lists(spec: RobotSpec, regenerate: str, source_names: list[str]) -> str:
    """CMakeLists.txt for the generated folder, from ``templates/CMakeLists.txt``; it lists
    ``source_names`` (one per function)."""
    template = (Path(__file__).parent / "templates" / "CMakeLists.txt").read_text(encoding="utf-8")
    top = "".join(f"# {line}\n" for line in banner_lines(spec, regenerate))
    listed = "".join(f"\n  {name}" for name in source_names)
    return top + (template.replace("@sources@", listed).replace("@robot@", spec.name)
                  .replace("@ROBOT@", spec.name.upper()))


def cleaned(c_text: str, header_stem: str) -> str:
    """CasADi's C made warning-free, checked against its header ``<header_stem>.h``,
    static where file-local and precision-generic: how every C file ctgen compiles from
    CasADi's code generator reaches the compiler (its own and Pinocchio's, in bench)."""
    return precision_generic(tighten_linkage(silence_unused_arguments(input_tests_once(c_text)), header_stem),
                             header_stem)


def function_source(f: GeneratedFunction, c_text: str, robot: str, top: str, first: bool) -> str:
    """One function's C file: the banner, then CasADi's code :func:`cleaned`."""
    return top + cleaned(configuration_once(c_text, robot, f.quantity, first), robot)


def sources(spec: RobotSpec, functions: list[GeneratedFunction], parameters: tuple,
            regenerate: str) -> EmittedSources:
    """All files for one robot: ``<r>_<quantity>.c`` per function, ``<r>.h`` and a ``CMakeLists.txt``.

    Parameters
    ----------
    spec : RobotSpec
    functions : list of GeneratedFunction
        From :func:`ctgen.codegen.pipeline.function_set`, in header order.
    parameters : tuple of (str, float)
        Entries of the runtime parameter vector p with their nominal values; empty when
        the numbers are compiled in.
    regenerate : str
        The command line that reproduces these files, for the banner.
    """
    problem = identifier_problem(spec.name)
    if problem:  # a RobotSpec built by hand, not by ctgen.spec.load
        raise SpecError(spec.source, "name", problem)
    robot = spec.name
    top = banner(spec, regenerate)
    generated = {f.quantity: casadi_source(f, robot) for f in functions}
    declarations = {quantity: casadi_declarations(h_text) for quantity, (_, h_text) in generated.items()}
    guard = f"{robot.upper()}_H"
    header = (
        top
        + f"#ifndef {guard}\n#define {guard}\n\n"
        + header_preamble(spec, parameters)
        + document_header(declarations, functions, robot)
        + "\n" + function_list_macro(robot, functions)
        + "\n" + controller_list_macro(robot, tuple(f.quantity for f in functions), spec.nq)
        + f"\n#endif /* {guard} */\n"
    )
    files = {source_name(robot, f.quantity): function_source(f, generated[f.quantity][0], robot, top, k == 0)
             for k, f in enumerate(functions)}
    work = {f.quantity: work_sizes(declarations[f.quantity], f.function.name()) for f in functions}
    names = [source_name(robot, f.quantity) for f in functions]
    return EmittedSources({**files, f"{robot}.h": header, "CMakeLists.txt": cmake_lists(spec, regenerate, names)},
                          work)
