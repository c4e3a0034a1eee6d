"""Compiled CasADi functions, cached on disk.

:func:`compile_function` turns a :class:`casadi.Function` into the same function
generated to C by CasADi's ``CodeGenerator``, compiled with the system C compiler
and loaded with :func:`casadi.external`. The shared library is cached in a user
directory (:func:`cache_dir`), keyed by a hash of the generated code, the
compiler's identity, the flags, the CasADi version and the platform, so a model
structure compiles once per machine and later runs load it in milliseconds.

Compile small pieces: a per-station kernel mapped over stations and points
compiles in about a second, a whole NLP in minutes. :func:`compile_in_background`
runs the compiler in a thread while the caller goes on with the VM function; a
process that exits first waits for it (or, on Ctrl-C, stops it: nothing half-built
enters the cache).

Safety:

* two processes building the same entry each build into their own temporary file
  and move it into place with an atomic rename; the loser's rename replaces an
  identical file;
* every entry has a sidecar record (``.json``) with the SHA-256 of the library and
  the key it was built for; a library whose bytes or record do not match (a
  truncated write, a file from another build) is rebuilt, as is one that
  ``casadi.external`` cannot load or whose inputs and outputs differ from the
  function it replaces;
* without a compiler, or when compilation fails, the function is returned as it is
  (CasADi's virtual machine) with one warning per process — never an error.

Switches, first match wins: :func:`set_enabled` (the CLI's ``--no-compile`` and a
problem file's ``[solver] compile = false`` call it), the ``enabled`` argument,
the environment variable ``ROTOROPT_COMPILE`` (``0``/``false``/``no``/``off``
turn compiling off). ``ROTOROPT_CACHE_DIR`` moves the cache, ``CC`` names the
compiler (default ``cc``), ``ROTOROPT_CFLAGS`` overrides the optimisation flags.

:func:`stats` reports the time spent generating code, compiling and loading,
separately from any solve time.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

__all__ = ["CompileStats", "Pending", "cache_dir", "compile_function", "compile_in_background",
           "enabled", "set_enabled", "stats",
           "reset_stats", "DEFAULT_FLAGS"]

#: -O2: within a few per cent of -O3 on the BEMT kernels and faster to compile.
DEFAULT_FLAGS = ("-O2", "-fPIC", "-shared")
_FALSE = {"0", "false", "no", "off"}
_LOCK = threading.Lock()
_OVERRIDE: bool | None = None
_LOADED: dict[str, ca.Function] = {}
#: Compiler processes running now (background builds are stopped when the process exits).
_RUNNING: set[subprocess.Popen] = set()
_THREADS: set[threading.Thread] = set()
_COMPILER_ID: dict[tuple, str | None] = {}
_WARNED = False


@dataclass
class CompileStats:
    """Time (s) and counts of this process's compilation work, apart from any solve."""

    codegen_time: float = 0.0
    compile_time: float = 0.0
    load_time: float = 0.0
    compiled: int = 0  # libraries built by this process
    loaded: int = 0  # libraries found in the disk cache
    rebuilt: int = 0  # cache entries found corrupted or foreign and built again
    fallbacks: int = 0  # functions left to the virtual machine

    @property
    def build_time(self) -> float:
        """Everything spent getting compiled functions: codegen + compile + load."""
        return self.codegen_time + self.compile_time + self.load_time


_STATS = CompileStats()


def stats() -> CompileStats:
    """This process's compilation statistics (a copy)."""
    return CompileStats(**vars(_STATS))


def reset_stats() -> None:
    global _STATS
    _STATS = CompileStats()


def set_enabled(flag: bool | None) -> None:
    """Switch compiling on or off for this process (``None``: back to the environment)."""
    global _OVERRIDE
    _OVERRIDE = None if flag is None else bool(flag)


def enabled(flag: bool | None = None) -> bool:
    """Whether functions are compiled: :func:`set_enabled`, then ``flag``, then the environment."""
    if _OVERRIDE is not None:
        return _OVERRIDE
    if flag is not None:
        return bool(flag)
    return os.environ.get("ROTOROPT_COMPILE", "1").strip().lower() not in _FALSE


def cache_dir() -> Path:
    """The directory of compiled libraries: ``ROTOROPT_CACHE_DIR`` or the platform's user cache."""
    env = os.environ.get("ROTOROPT_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("rotoropt")) / "compiled"


def _compiler() -> list[str]:
    return shlex.split(os.environ.get("CC") or "cc")


def _flags(optimise: str | None = None) -> tuple[str, ...]:
    env = os.environ.get("ROTOROPT_CFLAGS")
    extra = tuple(shlex.split(env)) if env else (optimise or "-O2",)
    return tuple(f for f in DEFAULT_FLAGS if not f.startswith("-O")) + extra


def _compiler_identity(cc: list[str]) -> str | None:
    """``cc --version``'s first line and the resolved path, or None if there is no compiler."""
    key = tuple(cc)
    if key not in _COMPILER_ID:
        exe = shutil.which(cc[0]) if cc else None
        ident = None
        if exe:
            try:
                out = subprocess.run([exe, *cc[1:], "--version"], capture_output=True, text=True,
                                     timeout=30)
                if out.returncode == 0:
                    ident = f"{os.path.realpath(exe)}|{out.stdout.strip().splitlines()[0]}"
            except (OSError, subprocess.SubprocessError, IndexError):
                ident = None
        _COMPILER_ID[key] = ident
    return _COMPILER_ID[key]


def _warn_once(message: str) -> None:
    global _WARNED
    _STATS.fallbacks += 1
    if not _WARNED:
        _WARNED = True
        warnings.warn(f"rotoropt: {message}; using CasADi's virtual machine instead "
                      "(slower, same results). Set ROTOROPT_COMPILE=0 to silence this.",
                      RuntimeWarning, stacklevel=3)


#: CasADi's zeros read in place of an absent input, as long as the longest input: an
#: initialised constant (in the library file: 8 MB for a 1M-double input); uninitialised it
#: is the same zeros in .bss, which takes no room in the file.
_ZEROS = re.compile(r"static const casadi_real casadi_zeros\[(\d+)\] =\s*\{0\.\};")


def _generate(fn: ca.Function) -> str:
    cg = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False, "verbose": False})
    cg.add(fn)
    return _ZEROS.sub(r"static casadi_real casadi_zeros[\1];", cg.dump())


def _same_signature(a: ca.Function, b: ca.Function) -> bool:
    if (a.n_in(), a.n_out()) != (b.n_in(), b.n_out()):
        return False
    return (all(a.sparsity_in(i) == b.sparsity_in(i) for i in range(a.n_in()))
            and all(a.sparsity_out(i) == b.sparsity_out(i) for i in range(a.n_out())))


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _load(fn: ca.Function, lib: Path, record: Path, key: str) -> ca.Function | None:
    """The cached library if it is intact and is the one built for ``key``; else None."""
    try:
        meta = json.loads(record.read_text())
        if meta.get("key") != key or meta.get("sha256") != _sha256(lib):
            return None
        out = ca.external(fn.name(), str(lib))
    except (OSError, ValueError, RuntimeError):
        return None
    return out if _same_signature(fn, out) else None


def _build(code: str, cc: list[str], flags: tuple[str, ...], lib: Path, record: Path,
           key: str) -> None:
    """Compile into a temporary file next to ``lib`` and move it into place atomically."""
    lib.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale_builds(lib.parent)
    # mkdtemp, not TemporaryDirectory: that one's exit-time finaliser would delete the
    # folder under a background build that the process is finishing at exit
    tmp = tempfile.mkdtemp(prefix="build-", dir=lib.parent)
    try:
        src = Path(tmp) / "f.c"
        src.write_text(code)
        tmp_lib = Path(tmp) / lib.name
        # its own process group, so that stopping it stops what it started (cc1, as)
        proc = subprocess.Popen([*cc, *flags, str(src), "-o", str(tmp_lib), "-lm"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=os.name == "posix")
        with _LOCK:
            _RUNNING.add(proc)
        try:
            out, err = proc.communicate(timeout=600)
        except subprocess.TimeoutExpired:
            _kill(proc)
            proc.communicate()
            raise
        finally:
            with _LOCK:
                _RUNNING.discard(proc)
        if proc.returncode != 0:
            msg = (err or out).strip().splitlines()
            raise RuntimeError(msg[-1] if msg else f"exit status {proc.returncode}")
        digest = _sha256(tmp_lib)
        tmp_rec = Path(tmp) / record.name
        tmp_rec.write_text(json.dumps({"key": key, "sha256": digest, "casadi": ca.__version__}))
        # library first, then its record: a record always describes a complete library
        os.replace(tmp_lib, lib)
        os.replace(tmp_rec, record)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@dataclass
class _Job:
    """One function to compile: its code, compiler, flags, cache key and paths."""

    fn: ca.Function
    code: str
    cc: list[str]
    flags: tuple[str, ...]
    key: str
    lib: Path
    record: Path


def _prepare(fn: ca.Function, optimise: str | None) -> _Job | ca.Function:
    """The job for ``fn``, or the function to use now (already loaded, or the VM)."""
    t0 = time.perf_counter()
    try:
        code = _generate(fn)
    except RuntimeError as exc:  # a node without code generation
        _STATS.codegen_time += time.perf_counter() - t0
        _warn_once(f"cannot generate C for {fn.name()} ({str(exc).splitlines()[-1]})")
        return fn
    cc = _compiler()
    flags = _flags(optimise)
    ident = _compiler_identity(cc)
    _STATS.codegen_time += time.perf_counter() - t0
    if ident is None:
        _warn_once(f"no working C compiler ({' '.join(cc) or 'cc'}; set CC to choose one)")
        return fn
    key = hashlib.sha256("\0".join(
        [code, ident, " ".join(flags), ca.__version__, sys.platform, sys.implementation.name]
    ).encode()).hexdigest()
    with _LOCK:
        if key in _LOADED:
            return _LOADED[key]
    lib = cache_dir() / f"{fn.name()}-{key[:24]}{_suffix()}"
    return _Job(fn, code, cc, flags, key, lib, lib.with_suffix(".json"))


def _cached(job: _Job) -> ca.Function | None:
    """The job's library from the disk cache, if it is there and intact."""
    t1 = time.perf_counter()
    out = _load(job.fn, job.lib, job.record, job.key) if job.lib.exists() else None
    _STATS.load_time += time.perf_counter() - t1
    if out is not None:
        _STATS.loaded += 1
        with _LOCK:
            _LOADED[job.key] = out
    return out


def _compile(job: _Job) -> BaseException | None:
    """Build the job's library (any thread); the error, or None."""
    t2 = time.perf_counter()
    try:
        _build(job.code, job.cc, job.flags, job.lib, job.record, job.key)
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        return exc
    finally:
        _STATS.compile_time += time.perf_counter() - t2
    return None


def _finish(job: _Job, error: BaseException | None, rebuilt: bool) -> ca.Function:
    """The built library loaded, or (with one warning) the VM function."""
    if error is not None:
        _warn_once(f"compiling {job.fn.name()} failed ({error})")
        return job.fn
    t3 = time.perf_counter()
    out = _load(job.fn, job.lib, job.record, job.key)
    _STATS.load_time += time.perf_counter() - t3
    if out is None:
        _warn_once(f"the library compiled for {job.fn.name()} does not load ({job.lib})")
        return job.fn
    _STATS.compiled += 1
    _STATS.rebuilt += rebuilt
    with _LOCK:
        _LOADED[job.key] = out
    return out


def compile_function(fn: ca.Function, *, enabled: bool | None = None,
                     optimise: str | None = None) -> ca.Function:
    """``fn`` compiled to machine code (cached), or ``fn`` itself when compiling is off or fails.

    The returned function has the same name, inputs and outputs and gives the same
    numbers; it can be called, mapped and embedded in other CasADi functions.
    Functions with free symbols or that CasADi cannot generate code for are returned
    unchanged (with one warning). ``optimise``: the optimisation flag (default -O2;
    ``ROTOROPT_CFLAGS`` overrides either).
    """
    if not globals()["enabled"](enabled):
        return fn
    job = _prepare(fn, optimise)
    if not isinstance(job, _Job):
        return job
    out = _cached(job)
    if out is not None:
        return out
    rebuilt = job.lib.exists() or job.record.exists()
    return _finish(job, _compile(job), rebuilt)


class Pending:
    """A compilation running in a background thread (:func:`compile_in_background`).

    :meth:`poll` returns the compiled function once it is built and loaded (loading
    happens in the calling thread), the VM function if compiling failed (with one
    warning), and None while the compiler runs.
    """

    def __init__(self, job: _Job | None, ready: ca.Function | None) -> None:
        self._job = job
        self._ready = ready
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        if job is not None and ready is None:
            self._rebuilt = job.lib.exists() or job.record.exists()
            self._thread = threading.Thread(target=self._run, name=f"compile {job.fn.name()}",
                                            daemon=True)
            with _LOCK:
                _THREADS.add(self._thread)
            self._thread.start()

    def _run(self) -> None:
        try:
            self._error = _compile(self._job)
        finally:
            with _LOCK:
                _THREADS.discard(self._thread)

    def poll(self) -> ca.Function | None:
        if self._ready is None and self._thread is not None and not self._thread.is_alive():
            self._ready = _finish(self._job, self._error, self._rebuilt)
        return self._ready

    def wait(self) -> ca.Function:
        """Block until :meth:`poll` has an answer and return it."""
        if self._thread is not None:
            self._thread.join()
        out = self.poll()
        return self._job.fn if out is None else out


def _remove_stale_builds(folder: Path, age_s: float = 3600.0) -> None:
    """Remove build folders a killed process left behind (older than an hour: a build
    running now in another process is not touched)."""
    now = time.time()
    for d in folder.glob("build-*"):
        try:
            if now - d.stat().st_mtime > age_s:
                shutil.rmtree(d, ignore_errors=True)
        except OSError:
            pass


def _kill(proc: subprocess.Popen) -> None:
    try:
        if os.name == "posix":
            os.killpg(proc.pid, 9)
        else:
            proc.kill()
    except (OSError, ProcessLookupError):
        pass


#: At exit, wait for unfinished background builds (True) or stop them (False).
FINISH_AT_EXIT = True


@atexit.register
def _finish_background_builds() -> None:
    """At exit, let unfinished background builds complete, so that a run shorter than
    the compiler still leaves its library for the next one (one line on stderr says so;
    Ctrl-C, or ``FINISH_AT_EXIT = False``, stops them instead). A stopped build's thread
    removes its temporary files: nothing half-built enters the cache."""
    with _LOCK:
        threads = list(_THREADS)
    if not threads:
        return
    try:
        if FINISH_AT_EXIT:
            print(f"rotoropt: finishing {len(threads)} compilation(s) for later runs "
                  "(Ctrl-C skips them)", file=sys.stderr, flush=True)
            for thread in threads:
                while thread.is_alive():
                    thread.join(timeout=0.2)
            return
    except KeyboardInterrupt:
        pass
    with _LOCK:
        procs = list(_RUNNING)
    for proc in procs:
        _kill(proc)
    for thread in threads:
        thread.join(timeout=2.0)


def compile_in_background(fn: ca.Function, *, enabled: bool | None = None,
                          optimise: str | None = None) -> Pending:
    """:func:`compile_function` without waiting for the compiler.

    Code generation and the cache lookup happen now (a cached library is ready at
    once); the compiler runs in a daemon thread, so the caller goes on with ``fn`` in
    the VM meanwhile. A process that exits first leaves no library behind (the build
    writes a temporary file and renames it into place when complete)."""
    if not globals()["enabled"](enabled):
        return Pending(None, fn)
    job = _prepare(fn, optimise)
    if not isinstance(job, _Job):
        return Pending(None, job)
    return Pending(job, _cached(job))


def _suffix() -> str:
    return {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")
