"""Codegen, pipeline (gen/ctgen/codegen/pipeline.py): options, the generated code as data, the
formulation ``auto`` picks, the banner's regenerate command and the guarded write."""

from __future__ import annotations

import dataclasses
import re

import pytest
from specs import planar2_with, replaced

import ctgen.spec
from ctgen import commands
from ctgen.codegen import pipeline
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.commands import options as verb_options
from ctgen.common.errors import SpecError, UsageError

#: Required functions of every spec, explicit dynamics too (docs/contracts.md, "Required functions");
#: the header may list more.
REQUIRED = ("M", "N", "G", "fd", "id", "dN_dq", "dN_ddq", "ct_pd")


@pytest.fixture(scope="module")
def planar2_code():
    return pipeline.generate(ctgen.spec.load("planar2"))


@pytest.fixture(scope="module")
def variant_spec(tmp_path_factory):
    """planar2's spec as a file in a folder of its own, one comment added: same robot
    name and numbers, another spec digest."""
    folder = tmp_path_factory.mktemp("specs") / "deep" / "folder"
    folder.mkdir(parents=True)
    path = folder / "arm.toml"
    path.write_bytes(ctgen.spec.builtin_text("planar2") + b"\n# a variant: another digest\n")
    return ctgen.spec.load(str(path))


@pytest.fixture(scope="module")
def variant_code(variant_spec):
    return pipeline.generate(variant_spec)


def _header_order(header: str, robot: str) -> list[str]:
    return re.findall(rf"^/\* {robot}_(\w+): ", header, re.MULTILINE)


def test_unknown_formulation_is_refused():
    with pytest.raises(ValueError, match="formulation must be one of auto, newton-euler, lagrange"):
        GenerationOptions(formulation="euler")
    for formulation in pipeline.FORMULATION_CHOICES:
        assert GenerationOptions(formulation=formulation).formulation == formulation


@pytest.mark.parametrize("options, flags", [
    (GenerationOptions(), ()),
    (GenerationOptions(symbolic_parameters=True), ("--symbolic-params",)),
    (GenerationOptions(model_error=True), ("--symbolic-params", "--model-error")),
    (GenerationOptions(formulation="lagrange"), ("--formulation", "lagrange")),
    (GenerationOptions(symbolic_parameters=True, formulation="newton-euler"),
     ("--symbolic-params", "--formulation", "newton-euler")),
])
def test_flags_reproduce_the_options(options, flags):
    assert options.flags() == flags
    # What the flags mean to ``ctgen generate``: the same options (model_error implies p).
    args = commands.parser().parse_args(["generate", "planar2", *options.flags()])
    parsed = verb_options.generation_options(args)
    assert parsed == options


def test_functions_are_listed_in_header_order(planar2_code):
    header = planar2_code.files["planar2.h"]
    assert list(planar2_code.quantities) == _header_order(header, "planar2")
    assert set(REQUIRED) <= set(planar2_code.quantities)
    # Each function's own C file defines it, and there is no other C file.
    for info in planar2_code.functions:
        assert info.name == f"planar2_{info.quantity}"
        assert re.search(rf"^CASADI_SYMBOL_EXPORT int {info.name}\(", planar2_code.files[f"{info.name}.c"],
                         re.MULTILINE)
    assert sorted(name for name in planar2_code.files if name.endswith(".c")) == sorted(
        f"{info.name}.c" for info in planar2_code.functions)


def test_instruction_counts_are_positive(planar2_code):
    counts = planar2_code.instructions
    assert set(counts) == set(planar2_code.quantities)
    assert all(isinstance(n, int) and n > 0 for n in counts.values()), counts
    # Each figure is the one the header documents for that function.
    block = r"^/\* planar2_(\w+): [^\n]*\n(?: \*[^\n]*\n)*? \*   work: [^\n]*; (\d+) SX instructions$"
    documented = dict(re.findall(block, planar2_code.files["planar2.h"], re.MULTILINE))
    assert {quantity: int(n) for quantity, n in documented.items()} == counts


def test_ports_and_parameters_of_compiled_in_numbers(planar2_code):
    assert planar2_code.robot == "planar2" and planar2_code.parameters == ()
    fd = planar2_code.function("fd")
    assert [p.name for p in fd.inputs] == ["q", "dq", "tau"]
    assert [(p.rows, p.cols) for p in fd.outputs] == [(2, 1)]
    with pytest.raises(KeyError):
        planar2_code.function("nothing")


def test_auto_takes_lagrange_for_planar2(planar2_code):
    # A planar two-link arm has a compact closed form, fewer operations than the recursion.
    assert planar2_code.formulation == "lagrange"
    assert planar2_code.options.formulation == pipeline.AUTO


def test_auto_takes_newton_euler_for_puma560():
    # Six joints: the closed form grows as O(n^3) terms, the recursion as O(n).
    assert pipeline.generate(ctgen.spec.load("puma560")).formulation == "newton-euler"


def test_regenerate_command_of_a_builtin():
    planar2 = ctgen.spec.load("planar2")
    assert pipeline.regenerate_command(planar2, GenerationOptions()) == "ctgen generate planar2 --name planar2"
    assert (pipeline.regenerate_command(ctgen.spec.load("planar2", "arm"), GenerationOptions(symbolic_parameters=True))
            == "ctgen generate planar2 --name arm --symbolic-params")
    with_selection = dataclasses.replace(planar2, load_options=("--tip link2",))
    assert (pipeline.regenerate_command(with_selection, GenerationOptions(formulation="lagrange"))
            == "ctgen generate planar2 --name planar2 --tip link2 --formulation lagrange")


def test_regenerate_command_of_a_file_names_only_the_file(variant_spec, variant_code):
    command = pipeline.regenerate_command(variant_spec, GenerationOptions())
    assert command == "ctgen generate arm.toml --name planar2"
    folder = str(variant_spec.reference).rsplit("/", 1)[0]
    assert "/" in variant_spec.reference and folder not in command
    # The banners carry it, and no file mentions the spec's folder.
    assert " * Regenerate: ctgen generate arm.toml --name planar2\n" in variant_code.files["planar2.h"]
    for name, text in variant_code.files.items():
        assert folder not in text, name
        assert "deep/folder" not in text, name


def test_write_writes_every_file(planar2_code, tmp_path):
    written = planar2_code.write(tmp_path / "out")
    assert sorted(p.name for p in written) == sorted(
        ["CMakeLists.txt", "planar2.h", *(f"planar2_{q}.c" for q in planar2_code.quantities)])
    for path in written:
        assert path.read_text() == planar2_code.files[path.name]


def test_writing_the_same_spec_twice_works(planar2_code, tmp_path):
    planar2_code.write(tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    planar2_code.write(tmp_path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_write_refuses_code_of_another_spec(planar2_code, variant_code, tmp_path):
    assert variant_code.spec_digest != planar2_code.spec_digest
    planar2_code.write(tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(UsageError, match=r"another spec .*--force"):
        variant_code.write(tmp_path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    variant_code.write(tmp_path, force=True)
    assert (tmp_path / "planar2.h").read_text() == variant_code.files["planar2.h"]


def test_write_refuses_a_header_ctgen_did_not_generate(planar2_code, tmp_path):
    header = tmp_path / "planar2.h"
    header.write_text("/* my own planar2.h */\n")
    with pytest.raises(UsageError, match=r"not generated by ctgen.*--force"):
        planar2_code.write(tmp_path)
    assert header.read_text() == "/* my own planar2.h */\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["planar2.h"]  # nothing else written either
    planar2_code.write(tmp_path, force=True)
    assert header.read_text() == planar2_code.files["planar2.h"]


def test_a_failed_write_leaves_existing_files_unchanged(planar2_code, variant_code, tmp_path):
    planar2_code.write(tmp_path / "out")
    before = {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir()}
    # A file that cannot be written (not text) fails while the others are staged.
    broken = dataclasses.replace(variant_code, files={**variant_code.files, "planar2_M.c": None})
    with pytest.raises(TypeError):
        broken.write(tmp_path / "out", force=True)
    assert {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder left


def _code_outside_comments(c_text: str) -> str:
    """C text without its /* */ and // comments (string literals aside, which ctgen's
    headers do not hold): what a compiler reads as code."""
    return re.sub(r"//[^\n]*", "", re.sub(r"/\*.*?\*/", "", c_text, flags=re.DOTALL))


def test_text_from_the_spec_never_becomes_code(tmp_path):
    # docs/contracts.md, "Habits": "Text from an input (names, descriptions) never becomes code".
    text = planar2_with('description = "', 'description = "x */ int injected_description; /* ')
    text = replaced(text, 'name = "theta1"', 'name = "theta1 */ int injected_joint; /*"')
    path = tmp_path / "evil.toml"
    path.write_text(text)
    try:
        robot = ctgen.spec.load(str(path))
    except SpecError:
        return  # refusing such names is one correct answer
    code = pipeline.generate(robot)
    for name, text in code.files.items():
        assert "injected" not in _code_outside_comments(text), name


def test_an_edited_spec_regenerates_in_place(tmp_path):
    """The user story: a payload changes, the spec is edited and generated again into the
    same folder. Same file, new contents: allowed without --force."""
    path = tmp_path / "arm.toml"
    original = ctgen.spec.builtin_text("planar2").decode()
    path.write_text(original)
    out = tmp_path / "out"
    first = pipeline.generate(ctgen.spec.load(str(path)))
    first.write(out)
    path.write_text(planar2_with("m2 = 1.0", "m2 = 1.5"))
    second = pipeline.generate(ctgen.spec.load(str(path)))
    assert second.spec_digest != first.spec_digest and second.spec_source == first.spec_source == "arm.toml"
    second.write(out)
    assert (out / "planar2.h").read_text() == second.files["planar2.h"]


def test_a_copy_of_the_same_spec_may_regenerate_the_folder(tmp_path):
    """Same contents under another file name: the same spec digest, so not another spec."""
    text = ctgen.spec.builtin_text("planar2")
    (tmp_path / "a.toml").write_bytes(text)
    (tmp_path / "b.toml").write_bytes(text)
    out = tmp_path / "out"
    pipeline.generate(ctgen.spec.load(str(tmp_path / "a.toml"))).write(out)
    pipeline.generate(ctgen.spec.load(str(tmp_path / "b.toml"))).write(out)
    assert "Spec: b.toml" in (out / "planar2.h").read_text()


def test_writing_drops_stale_generated_sources_and_keeps_the_users(planar2_code, tmp_path):
    """A function that is no longer generated (or the one-file layout's <r>.c) leaves the
    folder with the new set, so no build picks it up; a file of the user's stays."""
    out = tmp_path / "out"
    planar2_code.write(out)
    (out / "planar2_gone.c").write_text(planar2_code.files["planar2_M.c"])  # ctgen's banner
    (out / "planar2.c").write_text(planar2_code.files["planar2_N.c"])
    (out / "planar2_main.c").write_text("int main(void) { return 0; }\n")  # the user's
    assert pipeline.stale_sources(out, "planar2", planar2_code.files) == ["planar2_gone.c", "planar2.c"]
    planar2_code.write(out)
    assert sorted(p.name for p in out.iterdir()) == sorted([*planar2_code.files, "planar2_main.c"])
