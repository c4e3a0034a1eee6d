"""The compiled-function cache: same numbers as the VM, safe cache, graceful fallback."""

from __future__ import annotations

import os
import warnings

import casadi as ca
import numpy as np
import pytest

from rotoropt import compiled


def _function(name: str = "rotoropt_test_fn", scale: float = 2.0) -> ca.Function:
    x = ca.MX.sym("x", 3)
    y = ca.MX.sym("y")
    return ca.Function(name, [x, y], [scale * ca.sin(x) * y + ca.exp(-x)], ["x", "y"], ["z"])


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    """An empty cache directory and no memory of earlier loads or warnings."""
    monkeypatch.setenv("ROTOROPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(compiled, "_LOADED", {})
    monkeypatch.setattr(compiled, "_WARNED", False)
    compiled.set_enabled(None)
    return tmp_path


def _entries(folder):
    return sorted(p for p in folder.iterdir() if p.suffix in (".so", ".dylib", ".dll"))


def test_compiled_function_gives_the_vm_numbers_and_is_cached(fresh):
    fn = _function()
    before = compiled.stats()
    out = compiled.compile_function(fn)
    assert out is not fn and out.name() == fn.name()
    x = np.array([0.1, -0.7, 2.0])
    np.testing.assert_allclose(np.array(out(x, 0.3)), np.array(fn(x, 0.3)), rtol=0, atol=1e-15)
    assert len(_entries(fresh)) == 1
    after = compiled.stats()
    assert after.compiled == before.compiled + 1 and after.compile_time > before.compile_time
    # a second process finds the library on disk and does not compile
    compiled._LOADED.clear()
    again = compiled.compile_function(fn)
    assert compiled.stats().compiled == after.compiled
    assert compiled.stats().loaded == after.loaded + 1
    np.testing.assert_allclose(np.array(again(x, 0.3)), np.array(fn(x, 0.3)), rtol=0, atol=1e-15)


def test_a_long_input_does_not_make_a_long_library(fresh):
    """CasADi's zeros for an absent input are as long as the longest input: kept out of the
    library file (8 MB for the kernel's 1M-double polar table), still zeros."""
    x = ca.MX.sym("x", 1 << 20)
    i = ca.MX.sym("i")
    fn = ca.Function("rotoropt_test_long", [x, i], [2.0 * x[i] + 1.0])
    out = compiled.compile_function(fn)
    assert out is not fn
    (lib,) = _entries(fresh)
    assert lib.stat().st_size < (1 << 20)
    table = np.arange(1 << 20, dtype=float)
    assert float(out(table, 12345.0)) == 2.0 * 12345.0 + 1.0
    assert float(out.call([ca.DM(), 7.0])[0]) == 1.0  # an absent input reads the zeros


@pytest.mark.parametrize("damage", ["truncate", "foreign", "record"])
def test_a_corrupted_or_foreign_cache_entry_is_rebuilt(fresh, damage):
    fn = _function()
    compiled.compile_function(fn)
    (lib,) = _entries(fresh)

    def replace(data: bytes) -> None:
        # a new file moved over the entry: this process has the old one mapped
        tmp = lib.with_name("tmp-damage")
        tmp.write_bytes(data)
        os.replace(tmp, lib)

    if damage == "truncate":
        replace(lib.read_bytes()[:100])
    elif damage == "foreign":
        # a valid library of another function under this entry's name
        other = compiled.compile_function(_function("rotoropt_other_fn", 3.0))
        del other
        src = [p for p in _entries(fresh) if p.name.startswith("rotoropt_other_fn")][0]
        replace(src.read_bytes())
    else:
        lib.with_suffix(".json").write_text("{not json")
    compiled._LOADED.clear()
    n = compiled.stats().rebuilt
    out = compiled.compile_function(fn)
    assert out is not fn
    assert compiled.stats().rebuilt == n + 1
    x = np.array([0.4, 0.5, 0.6])
    np.testing.assert_allclose(np.array(out(x, 1.5)), np.array(fn(x, 1.5)), rtol=0, atol=1e-15)


def test_without_a_compiler_the_vm_is_used_with_one_warning(fresh, monkeypatch):
    monkeypatch.setenv("CC", str(fresh / "no-such-compiler"))
    monkeypatch.setattr(compiled, "_COMPILER_ID", {})
    with pytest.warns(RuntimeWarning, match="no working C compiler") as rec:
        a = compiled.compile_function(_function())
        b = compiled.compile_function(_function("rotoropt_other_fn"))
    assert len([w for w in rec if "virtual machine" in str(w.message)]) == 1
    assert a.name() == "rotoropt_test_fn" and b.name() == "rotoropt_other_fn"
    assert not _entries(fresh)


def test_a_failing_compiler_falls_back_too(fresh, monkeypatch):
    monkeypatch.setenv("ROTOROPT_CFLAGS", "-O2 -fno-such-flag-anywhere")
    with pytest.warns(RuntimeWarning, match="failed"):
        out = compiled.compile_function(_function())
    assert out.name() == "rotoropt_test_fn"
    assert not _entries(fresh)


@pytest.mark.parametrize("how", ["env", "switch", "argument"])
def test_compiling_can_be_switched_off(fresh, monkeypatch, how):
    fn = _function()
    if how == "env":
        monkeypatch.setenv("ROTOROPT_COMPILE", "0")
        out = compiled.compile_function(fn)
    elif how == "switch":
        compiled.set_enabled(False)
        try:
            out = compiled.compile_function(fn, enabled=True)
        finally:
            compiled.set_enabled(None)
    else:
        out = compiled.compile_function(fn, enabled=False)
    assert out is fn
    assert not _entries(fresh)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compiled.compile_function(fn, enabled=False)


def test_problem_file_and_cli_switches(tmp_path, monkeypatch):
    """``[solver] compile = false`` and ``--no-compile`` switch compiling off; a bad value is refused."""
    from test_problem_file import base_problem, write_problem, write_turbine

    from rotoropt.errors import InputError
    from rotoropt.problem.reader import load_problem

    write_turbine(tmp_path)
    doc = base_problem()
    try:
        doc["solver"]["compile"] = True
        load_problem(write_problem(tmp_path, doc))
        assert compiled.enabled(True)
        doc["solver"]["compile"] = False
        load_problem(write_problem(tmp_path, doc))
        assert not compiled.enabled(True)
        compiled.set_enabled(None)
        doc["solver"]["compile"] = "no"
        with pytest.raises(InputError, match="compile"):
            load_problem(write_problem(tmp_path, doc))
        from rotoropt import cli

        args = cli.build_parser().parse_args(["surface", "x", "--tsr", "7", "--pitch", "0",
                                              "--no-compile"])
        assert args.no_compile
        assert cli.main(["polar", str(tmp_path / "missing.dat"), "--no-compile"]) == 2
        assert not compiled.enabled(True)
    finally:
        compiled.set_enabled(None)


def test_a_background_compilation_is_the_same_function_once_ready(fresh):
    fn = _function("rotoropt_background_fn")
    job = compiled.compile_in_background(fn)
    out = job.wait()
    assert out is not fn and job.poll() is out
    x = np.array([0.3, 1.1, -2.0])
    np.testing.assert_allclose(np.array(out(x, 0.7)), np.array(fn(x, 0.7)), rtol=0, atol=1e-15)
    assert len(_entries(fresh)) == 1
    # a later process finds it in the cache: ready at once, no thread
    compiled._LOADED.clear()
    again = compiled.compile_in_background(fn)
    assert again.poll() is not None and again.poll() is not fn


def test_a_background_compilation_that_fails_gives_the_vm_function(fresh, monkeypatch):
    monkeypatch.setenv("ROTOROPT_CFLAGS", "-O1 -fno-such-flag-anywhere")
    fn = _function("rotoropt_background_fail")
    job = compiled.compile_in_background(fn)
    with pytest.warns(RuntimeWarning, match="failed"):
        out = job.wait()
    assert out is fn and job.poll() is fn
    assert not _entries(fresh)
    assert compiled.compile_in_background(fn, enabled=False).poll() is fn


@pytest.mark.parametrize("finish", [True, False])
def test_a_process_exiting_during_a_background_build(tmp_path, finish):
    """At exit the build is finished (the library and its record in the cache, for the
    next run) or, with FINISH_AT_EXIT off, stopped: then no library, no record and no
    temporary build folder, and the exit does not wait for the (slow) compiler."""
    import subprocess
    import sys
    import time

    slow = tmp_path / "slowcc"
    pause = 3 if finish else 30
    slow.write_text('#!/bin/sh\ncase "$1" in --version) exec cc --version;; esac\n'
                    f'sleep {pause}\nexec cc "$@"\n')
    slow.chmod(0o755)
    cache = tmp_path / "cache"
    code = ("import time, casadi as ca; from rotoropt import compiled\n"
            f"compiled.FINISH_AT_EXIT = {finish}\n"
            "x = ca.MX.sym('x'); f = ca.Function('rotoropt_exit_fn', [x], [ca.sin(x)])\n"
            "job = compiled.compile_in_background(f); time.sleep(0.5)\n"
            "assert job.poll() is None\n")
    env = dict(os.environ, CC=str(slow), ROTOROPT_CACHE_DIR=str(cache), ROTOROPT_COMPILE="1")
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=60,
                         capture_output=True, text=True)
    left = sorted(p.name for p in cache.iterdir()) if cache.exists() else []
    if finish:
        assert "finishing 1 compilation" in run.stderr
        assert [n for n in left if n.endswith((".so", ".dylib", ".dll"))], left
        assert [n for n in left if n.endswith(".json")] and not [n for n in left
                                                                 if n.startswith("build-")]
    else:
        assert time.perf_counter() - t0 < 15
        assert not left, left
