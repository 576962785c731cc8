"""Commands (gen/ctgen/commands/): the help of every option, the deprecated --control-law, the
guarded overwrite of another robot's code and ``derivatives --json``, through
``ctgen.commands.main`` in this process (stdout and stderr by capsys)."""

from __future__ import annotations

import argparse
import json

import pytest

from ctgen import commands


def _subparsers(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return action


def _documented(action: argparse.Action) -> bool:
    return isinstance(action.help, str) and len(action.help.strip()) > 3


def _main(argv) -> int:
    try:
        return commands.main(argv)
    except SystemExit as exc:  # argparse's own exits (--help, a bad option)
        return exc.code


def test_every_option_of_every_verb_has_help():
    top = commands.parser()
    verbs = _subparsers(top)
    assert set(verbs.choices) == set(commands.VERBS)
    undocumented = []
    for name, sub in sorted(verbs.choices.items()):
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
                continue
            if not _documented(action):
                undocumented.append(f"{name} {'/'.join(action.option_strings) or action.dest}")
    assert undocumented == []
    # ... and every verb a one-line help in the verb list.
    for choice in verbs._choices_actions:
        assert _documented(choice) and "\n" not in choice.help, choice.dest


def test_top_level_help_has_no_rest_markup(capsys):
    assert _main(["--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: ctgen")
    assert commands.DESCRIPTION.split()[0] in out
    assert "`" not in out, out
    assert "`" not in commands.parser().description


@pytest.mark.parametrize("verb", sorted(commands.VERBS))
def test_verb_help_has_no_rest_markup(verb, capsys):
    assert _main([verb, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: ctgen {verb}")
    assert "``" not in out, out


def test_control_law_is_deprecated_but_works(tmp_path, capsys):
    out = tmp_path / "lagrange"
    assert _main(["generate", "planar2", "--control-law", "lagrange", "-o", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "deprecated" in err[0] and "--formulation" in err[0]
    header = (out / "planar2.h").read_text()
    assert "by M and N of the Lagrange derivation" in header
    assert "recursive Newton-Euler" not in header


def test_control_law_selects_the_formulation(tmp_path, capsys):
    # planar2's automatic choice is Lagrange too: the other value shows the option is used.
    out = tmp_path / "ne"
    assert _main(["generate", "planar2", "--control-law", "newton-euler", "-o", str(out)]) == 0
    assert "deprecated" in capsys.readouterr().err
    header = (out / "planar2.h").read_text()
    assert "by recursive Newton-Euler" in header
    assert "by M and N of the Lagrange derivation" not in header
    # The banner records the current option, not the deprecated one.
    assert "--formulation newton-euler" in header and "--control-law" not in header


def test_generate_refuses_to_overwrite_another_robots_code(tmp_path, capsys):
    out = tmp_path / "puma560"
    assert _main(["generate", "puma560", "-o", str(out)]) == 0
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "Spec: puma560 (built-in)" in before["puma560.h"].decode()

    assert _main(["generate", "planar2", "--name", "puma560", "-o", str(out)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and "--force" in err[0], err
    assert err[0].startswith("ctgen generate: ")
    assert captured.out == ""  # no file listed: none written
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before

    assert _main(["generate", "planar2", "--name", "puma560", "-o", str(out), "--force"]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    lines = captured.out.splitlines()
    assert lines[:2] == [str(out / "CMakeLists.txt"), str(out / "puma560.h")]
    assert lines[2].startswith(f"{out / 'puma560'}_<quantity>.c, one per function: M N G ") and len(lines) == 3
    header = (out / "puma560.h").read_text()
    assert "Spec: planar2 (built-in)" in header and "#define PUMA560_NQ 2" in header


def test_derivatives_json(tmp_path, capsys):
    target = tmp_path / "d.json"
    assert _main(["derivatives", "planar2", "--samples", "3", "--json", str(target)]) == 0
    out = capsys.readouterr().out
    assert "planar2: 3 seeded random states per check" in out and f"wrote {target}" in out
    data = json.loads(target.read_text())
    assert data["passed"] is True and data["samples"] == 3 and data["robot"] == "planar2"
    assert isinstance(data["checks"], list) and data["checks"]
    for check in data["checks"]:
        assert set(check) == {"quantity", "reference", "tolerance", "worst", "passed"}
        assert check["passed"] is True and 0 <= check["worst"] <= check["tolerance"]
    assert {c["quantity"] for c in data["checks"]} >= {"dN_dq", "dN_ddq"}


def test_generate_into_a_path_that_is_a_file_is_bad_input(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("mine")
    assert _main(["generate", "planar2", "-o", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(target) in err[0], err
    assert target.read_text() == "mine"


def test_generate_over_a_folder_named_like_the_header_is_bad_input(tmp_path, capsys):
    (tmp_path / "planar2.h").mkdir()
    assert _main(["generate", "planar2", "-o", str(tmp_path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["planar2.h"]


def test_a_forced_generate_that_fails_writes_nothing(tmp_path, capsys):
    (tmp_path / "planar2.h").mkdir()
    status = _main(["generate", "planar2", "-o", str(tmp_path), "--force"])
    assert status in (1, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["planar2.h"]
