"""Build, host (gen/ctgen/build/host.py) and build, cache (gen/ctgen/build/cache.py): cached compilation,
cache keys, the ctypes binding of generated functions and the cached generation."""

from __future__ import annotations

import json
import os
import re
import shutil
import stat
import subprocess
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import ctgen.spec
from ctgen.build import cache, host
from ctgen.codegen import pipeline

#: planar2's numbers (gen/ctgen/robots/planar2.toml): unit point masses on unit links.
M1 = M2 = A1 = A2 = 1.0
#: Finite differences of the O(10) N with step 1e-6: truncation h^2 |N'''| ~ 1e-11 and
#: rounding eps |N| / h ~ 2e-9, so 1e-6 (absolute, N m per rad) is a wide margin.
FD_STEP = 1e-6
FD_ACCURACY = 1e-6
#: One compiled expression against the same closed form by numpy: rounding only.
ROUNDING = 1e-12

# The table of docs/contracts.md, "Required functions": inputs in order, then output shapes.
REQUIRED_PORTS = {
    "M": (["q"], [(2, 2)]),
    "N": (["q", "dq"], [(2, 1)]),
    "G": (["q"], [(2, 1)]),
    "fd": (["q", "dq", "tau"], [(2, 1)]),
    "id": (["q", "dq", "qdd"], [(2, 1)]),
    "dN_dq": (["q", "dq"], [(2, 2)]),
    "dN_ddq": (["q", "dq"], [(2, 2)]),
    "ct_pd": (["q", "dq", "qr", "dqr", "ddqr", "kp", "kv"], [(2, 1)]),
}

_FUNCTION = re.compile(r"^/\* planar2_(\w+): ")
_PORT = re.compile(r"^ \*   (in|out) +(\d+) +(\w+) +\[(\d+)(?:x(\d+))?\]")


def header_ports(header: str) -> dict:
    """{quantity: {"in": [(name, rows, cols)], "out": [...]}} from the header's comments."""
    ports, current = {}, None
    for line in header.splitlines():
        found = _FUNCTION.match(line)
        if found:
            current = ports.setdefault(found.group(1), {"in": [], "out": []})
            continue
        found = _PORT.match(line)
        if found and current is not None:
            direction, index, name, rows, cols = found.groups()
            assert int(index) == len(current[direction])
            current[direction].append((name, int(rows), int(cols or 1)))
        elif not line.startswith(" *"):
            current = None
    return ports


def test_compile_library_is_cached(planar2_dir, planar2_lib, monkeypatch):
    first = host.compile_library(planar2_dir, "planar2", quantities=tuple(planar2_lib.functions))
    assert first == planar2_lib.path and first.exists()
    stamp = first.stat().st_mtime_ns

    def no_compiler(command, cwd=None):
        raise AssertionError(f"recompiled: {command}")

    monkeypatch.setattr(host, "run_tool", no_compiler)
    second = host.compile_library(planar2_dir, "planar2", quantities=tuple(planar2_lib.functions))
    assert second == first
    assert second.stat().st_mtime_ns == stamp
    # Other flags are another key, so another library (and here: a compile).
    with pytest.raises(AssertionError, match="recompiled"):
        host.compile_library(planar2_dir, "planar2", ("-O0",))


def test_content_digest_changes_with_one_byte(tmp_path):
    path = tmp_path / "arm.c"
    path.write_bytes(b"int arm(void) { return 1; }\n")
    before = cache.content_digest([path], ["cc", "-O2"])
    assert re.fullmatch(r"[0-9a-f]{20}", before)
    assert cache.content_digest([path], ["cc", "-O2"]) == before  # deterministic
    path.write_bytes(b"int arm(void) { return 2; }\n")
    assert cache.content_digest([path], ["cc", "-O2"]) != before
    path.write_bytes(b"int arm(void) { return 1; }\n")
    assert cache.content_digest([path], ["cc", "-O2"]) == before
    assert cache.content_digest([path], ["cc", "-O3"]) != before  # flags are part of the key
    renamed = tmp_path / "arm2.c"
    renamed.write_bytes(path.read_bytes())
    assert cache.content_digest([renamed], ["cc", "-O2"]) != before  # so is the file name


def test_content_digest_ignores_the_order_of_files(tmp_path):
    a, b = tmp_path / "a.c", tmp_path / "b.h"
    a.write_text("a")
    b.write_text("b")
    assert cache.content_digest([a, b], []) == cache.content_digest([b, a], [])


def test_ports_are_read_from_the_c_and_match_the_header(planar2_dir, planar2_lib):
    documented = header_ports((planar2_dir / "planar2.h").read_text())
    assert set(planar2_lib.functions) <= set(documented)
    for quantity, function in planar2_lib.functions.items():
        doc = documented[quantity]
        assert function.input_names == [name for name, _, _ in doc["in"]], quantity
        assert function.output_names == [name for name, _, _ in doc["out"]], quantity
        assert [(s.rows, s.cols) for s in function.inputs] == [(r, c) for _, r, c in doc["in"]], quantity
        assert [(s.rows, s.cols) for s in function.outputs] == [(r, c) for _, r, c in doc["out"]], quantity


@pytest.mark.parametrize("quantity", sorted(REQUIRED_PORTS))
def test_ports_are_the_designed_ones(planar2_lib, quantity):
    inputs, outputs = REQUIRED_PORTS[quantity]
    function = planar2_lib[quantity]
    assert function.name == f"planar2_{quantity}"
    assert function.input_names == inputs
    assert all((s.rows, s.cols) == (2, 1) for s in function.inputs)
    assert [(s.rows, s.cols) for s in function.outputs] == outputs


def test_wrong_input_size_raises_value_error(planar2_lib):
    with pytest.raises(ValueError, match="planar2_M input q: expected 2 values"):
        planar2_lib["M"]([0.1])
    with pytest.raises(ValueError, match="dq"):
        planar2_lib.N([0.1, 0.2], [0.1, 0.2, 0.3])
    with pytest.raises(TypeError, match="takes 2 inputs, got 1"):
        planar2_lib["N"]([0.1, 0.2])


def test_attribute_call_returns_the_one_output(planar2_lib):
    q = np.array([0.3, -1.1])
    M = planar2_lib.M(q)
    assert isinstance(M, np.ndarray) and M.shape == (2, 2)
    np.testing.assert_array_equal(M, planar2_lib["M"](q)[0])
    N = planar2_lib.N(q, [0.5, -0.2])
    assert N.shape == (2,)
    # Lewis et al. Example 2.2-2: M22 = m2 a2^2, M12 = m2 (a2^2 + a1 a2 cos q2).
    assert M[1, 1] == pytest.approx(M2 * A2**2, abs=ROUNDING)
    assert M[0, 1] == pytest.approx(M2 * (A2**2 + A1 * A2 * np.cos(q[1])), abs=ROUNDING)


def test_matrices_come_back_column_major(planar2_lib):
    # dN/dq is not symmetric, so a transposed reshape shows: compare with finite differences.
    q, dq = np.array([0.4, 0.9]), np.array([1.3, -0.7])
    columns = []
    for j in range(2):
        e = np.zeros(2)
        e[j] = FD_STEP
        columns.append((planar2_lib.N(q + e, dq) - planar2_lib.N(q - e, dq)) / (2 * FD_STEP))
    reference = np.column_stack(columns)
    assert np.abs(reference - reference.T).max() > 1e5 * FD_ACCURACY  # a transpose would fail below
    np.testing.assert_allclose(planar2_lib.dN_dq(q, dq), reference, atol=FD_ACCURACY)


def test_unknown_attribute_names_the_robot(planar2_lib):
    with pytest.raises(AttributeError, match=r"planar2 has no generated function 'regressor'"):
        _ = planar2_lib.regressor
    assert not hasattr(planar2_lib, "no_such_quantity")
    assert "M" in dir(planar2_lib) and "fd" in dir(planar2_lib)
    assert planar2_lib.fd.__doc__ == "planar2_fd(q, dq, tau) -> qdd"


def test_cached_generation_is_generated_once_and_its_manifest_round_trips(tmp_path, monkeypatch):
    monkeypatch.setenv("CTGEN_CACHE", str(tmp_path / "cache"))
    spec = ctgen.spec.load("planar2")
    folder, fresh = cache.cached_generation(spec)
    assert folder.parent == tmp_path / "cache" / "generated"
    assert sorted(p.name for p in folder.iterdir()) == sorted([*fresh.files, pipeline.MANIFEST])
    assert sorted(fresh.files) == sorted(["CMakeLists.txt", "planar2.h", *(f"planar2_{q}.c" for q in fresh.quantities)])
    for name, text in fresh.files.items():
        assert (folder / name).read_text() == text

    def no_generation(*args, **kwargs):
        raise AssertionError("generated again")

    monkeypatch.setattr(cache, "generate", no_generation)
    again_folder, cached = cache.cached_generation(spec)
    assert again_folder == folder
    assert cached.files == {}  # from the manifest: data only
    assert cached == fresh  # every field but the file texts
    assert cached.quantities == fresh.quantities and cached.instructions == fresh.instructions
    assert cached.function("fd").inputs == fresh.function("fd").inputs
    assert json.loads((folder / pipeline.MANIFEST).read_text()) == json.loads(json.dumps(fresh.manifest()))


def test_cached_generation_keys_on_the_options(tmp_path, monkeypatch):
    monkeypatch.setenv("CTGEN_CACHE", str(tmp_path / "cache"))
    spec = ctgen.spec.load("planar2")
    folder, _ = cache.cached_generation(spec)
    symbolic_folder, symbolic = cache.cached_generation(spec, pipeline.GenerationOptions(symbolic_parameters=True))
    assert symbolic_folder != folder
    assert symbolic.parameter_names == ("m1", "m2", "a1", "a2", "g")
    # The manifest keeps the parameters and options through JSON.
    back = pipeline.from_manifest(json.loads(json.dumps(symbolic.manifest())))
    assert back == symbolic
    assert back.parameters == (("m1", 1.0), ("m2", 1.0), ("a1", 1.0), ("a2", 1.0), ("g", 9.8))
    assert back.options.symbolic_parameters is True



def test_content_digest_tells_apart_files_that_concatenate_alike(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    one.mkdir()
    two.mkdir()
    # a.c = "1", b.c = "2b.c3" and a.c = "1b.c2", b.c = "3" both hash the bytes "a.c1b.c2b.c3".
    (one / "a.c").write_text("1")
    (one / "b.c").write_text("2b.c3")
    (two / "a.c").write_text("1b.c2")
    (two / "b.c").write_text("3")
    assert (cache.content_digest([one / "a.c", one / "b.c"], [])
            != cache.content_digest([two / "a.c", two / "b.c"], []))


def test_content_digest_tells_apart_flag_lists_that_concatenate_alike():
    # Two flags "-DA", "B" (a macro A and a file B) against one flag "-DAB" (a macro AB).
    assert cache.content_digest([], ["cc", "-DA", "B"]) != cache.content_digest([], ["cc", "-DAB"])


# -- one object per generated function -------------------------------------------------


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    """A cache of this test's own, so that what it compiles is what it counts."""
    monkeypatch.setenv("CTGEN_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def logging_compiler(tmp_path, monkeypatch):
    """CC: a wrapper that logs the source of every compile (-c) and runs cc; returns
    a function giving the file names compiled so far."""
    log = tmp_path / "compiled.log"
    wrapper = tmp_path / "cc-logged"
    wrapper.write_text(f'#!/bin/sh\nfor a in "$@"; do case "$a" in *.c) echo "${{a##*/}}" >> "{log}";; esac; done\n'
                       'exec cc "$@"\n')
    wrapper.chmod(wrapper.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setenv("CC", str(wrapper))
    return lambda: log.read_text().split() if log.exists() else []


def _objects(cache_root):
    return sorted(p.name for p in (cache_root / "obj").glob("*/*.o"))


def test_each_function_is_its_own_cached_object_and_recompiles_alone(planar2_dir, tmp_path, fresh_cache,
                                                                     logging_compiler):
    folder = tmp_path / "planar2"
    shutil.copytree(planar2_dir, folder)
    first = host.compile_objects(folder, "planar2", ("M", "N", "fd"))
    assert [p.name for p in first] == ["planar2_M.o", "planar2_N.o", "planar2_fd.o"]
    assert sorted(logging_compiler()) == ["planar2_M.c", "planar2_N.c", "planar2_fd.c"]
    assert host.compile_objects(folder, "planar2", ("fd", "M", "N")) == [first[2], first[0], first[1]]
    assert len(logging_compiler()) == 3  # all cached
    source = folder / "planar2_N.c"
    source.write_text(source.read_text() + "/* changed */\n")
    again = host.compile_objects(folder, "planar2", ("M", "N", "fd"))
    assert logging_compiler()[3:] == ["planar2_N.c"]  # the changed function only
    assert again[0] == first[0] and again[2] == first[2] and again[1] != first[1]
    assert _objects(fresh_cache) == ["planar2_M.o", "planar2_N.o", "planar2_N.o", "planar2_fd.o"]
    assert not list(fresh_cache.rglob("*.partial"))


def test_concurrent_builds_of_the_same_objects_agree(planar2_dir, fresh_cache):
    """Two builders at once (pytest-xdist runs two processes on one cache): each object
    appears complete or not at all, and both callers get the same paths."""
    quantities = ("M", "N", "G", "C", "fd", "id")
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda _: host.compile_objects(planar2_dir, "planar2", quantities), range(2)))
    assert results[0] == results[1] and all(p.exists() for p in results[0])
    assert len(_objects(fresh_cache)) == len(quantities) and not list(fresh_cache.rglob("*.partial"))


def test_a_program_links_only_the_functions_it_calls(planar2_dir, tmp_path, fresh_cache):
    library = host.static_library(host.compile_objects(planar2_dir, "planar2"), "planar2")
    (tmp_path / "main.c").write_text(
        '#include "planar2.h"\nint main(void) {\n'
        "  const casadi_real q[2] = {0.1, 0.2}, z[2] = {0, 0};\n"
        "  const casadi_real *arg[planar2_ct_pd_SZ_ARG] = {q, z, q, z, z, z, z};\n"
        "  casadi_real tau[2];\n  casadi_real *res[planar2_ct_pd_SZ_RES] = {tau};\n"
        "  return planar2_ct_pd(arg, res, 0, 0, 0);\n}\n")
    host.run_tool(["cc", *host.STRICT_FLAGS, f"-I{planar2_dir}", "main.c", str(library), "-lm", "-o", "app"],
                   cwd=tmp_path)
    defined = subprocess.run(["nm", "--defined-only", str(tmp_path / "app")], capture_output=True, text=True,
                             check=True).stdout
    assert re.search(r" T planar2_ct_pd$", defined, re.MULTILINE)
    for absent in ("planar2_M", "planar2_fd", "planar2_lin_F", "planar2_regressor"):
        assert not re.search(rf" T {absent}$", defined, re.MULTILINE), absent
    assert subprocess.run([str(tmp_path / "app")], check=False).returncode == 0


def test_simulate_and_validate_share_objects_and_a_second_build_compiles_nothing(planar2_dir, fresh_cache,
                                                                                logging_compiler):
    program = host.build_runtime_program(planar2_dir, "planar2")
    generated = [name for name in logging_compiler() if name.startswith("planar2_")]
    # ctgen_sim calls fd and the control laws (and the tip's fk for the task laws, theta and
    # M for the adaptive laws' start and default Kd), not the regressor or the
    # linearisation: only those were compiled
    assert "planar2_fd.c" in generated and "planar2_ct_pd.c" in generated
    assert "planar2_regressor.c" not in generated and "planar2_lin_F.c" not in generated
    defined = subprocess.run(["nm", "--defined-only", str(program)], capture_output=True, text=True,
                             check=True).stdout
    assert " T planar2_fd\n" in defined and " T planar2_lin_F\n" not in defined
    count = len(logging_compiler())
    # the ctypes library of the same functions reuses the objects: it links, compiles nothing
    library = host.load_library(planar2_dir, "planar2", ("fd", "ct_pd"))
    assert len(logging_compiler()) == count
    np.testing.assert_allclose(library.fd([0.1, 0.2], [0, 0], library.ct_pd([0.1, 0.2], [0, 0], [0.1, 0.2],
                                                                         [0, 0], [0, 0], [1, 1], [1, 1])),
                               [0, 0], atol=ROUNDING)
    assert host.build_runtime_program(planar2_dir, "planar2") == program  # cached as a whole
    assert len(logging_compiler()) == count
    assert not [p for p in fresh_cache.rglob("*") if p.name.endswith(".partial")]


def test_a_missing_source_names_it(planar2_dir, tmp_path, fresh_cache):
    folder = tmp_path / "planar2"
    shutil.copytree(planar2_dir, folder)
    os.remove(folder / "planar2_fd.c")
    with pytest.raises(host.BuildError, match=r"planar2_fd.c: missing \(the header lists fd\)"):
        host.compile_objects(folder, "planar2")
