"""The results-folder policy: one writer per folder, only rotoropt's own files touched.

Every command that writes a folder of results (``run``, schedules, ``study``,
``surface``) opens it through :func:`open_folder`:

* a run without ``--out`` writes ``results/<name>`` (:func:`results_folder`);
* ``--out ''`` and a path that is a file are refused (exit 2);
* a lock file ``.rotoropt.lock`` holding the writer's pid and host makes a second
  run into the same folder refuse with a clear error; a lock whose process is gone
  (a killed run) is stale and taken over;
* rotoropt lists the files it writes in ``.rotoropt-manifest.json``. A folder that
  holds files not in that manifest (a user's ``blade.csv``) is refused unless
  ``force``; with ``force`` only the files rotoropt writes are replaced (and a
  ``summary.json`` is removed first, whoever wrote it);
* the files of an earlier run listed in the manifest (a ``point_2/`` that this run
  does not make) are removed before anything is solved, except the ones the
  command keeps (a study's ``points.jsonl``);
* an interrupted or failed run removes the files it wrote (so no partial table
  can pass for a result) and records ``"status": "interrupted"``.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
from collections.abc import Iterable, Iterator
from pathlib import Path

from rotoropt.errors import EnvironmentFault, InputError
from rotoropt.files import atomicfile
from rotoropt.version import __version__

__all__ = ["LOCK_NAME", "MANIFEST_NAME", "OutputFolder", "check_out_arg", "open_folder",
           "results_folder"]

LOCK_NAME = ".rotoropt.lock"
MANIFEST_NAME = ".rotoropt-manifest.json"
_OWN = {LOCK_NAME, MANIFEST_NAME}


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    except OSError:  # pragma: no cover
        return False
    return True


class OutputFolder:
    """An open results folder (see the module docstring); use :func:`open_folder`."""

    def __init__(self, path: Path, field: str) -> None:
        self.path = path
        self.field = field
        self.written: list[str] = []
        self._previous: list[str] = []
        self._lock_fd: int | None = None

    # ------------------------------------------------------------------ opening

    def _manifest(self) -> dict | None:
        p = self.path / MANIFEST_NAME
        if not p.is_file():
            return None
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(doc, dict) or doc.get("tool") != "rotoropt" or \
                not isinstance(doc.get("files"), list):
            return None
        return doc

    def _lock(self) -> None:
        lock = self.path / LOCK_NAME
        me = {"pid": os.getpid(), "host": socket.gethostname()}
        for _ in range(2):
            try:
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    holder = json.loads(lock.read_text(encoding="utf-8"))
                    pid, host = int(holder["pid"]), str(holder.get("host", ""))
                except (OSError, ValueError, KeyError, TypeError):
                    pid, host = -1, me["host"]
                if host == me["host"] and (pid <= 0 or not _pid_alive(pid)):
                    lock.unlink(missing_ok=True)  # stale: its run was killed
                    continue
                raise InputError(f"another rotoropt run (pid {pid} on {host}) is writing this "
                                 f"folder; wait for it or choose another folder (a stale lock "
                                 f"can be removed: {LOCK_NAME})", source=os.fspath(self.path),
                                 field=self.field) from None
            except OSError as exc:
                raise EnvironmentFault("write in the folder", self.path, exc) from None
            try:
                os.write(fd, json.dumps(me).encode())
            finally:
                os.close(fd)
            self._lock_fd = 1
            return
        raise InputError("cannot take the folder's lock", source=os.fspath(self.path),
                         field=self.field)  # pragma: no cover

    def open(self, *, force: bool, keep: Iterable[str] = ()) -> None:
        p = self.path
        try:
            p.mkdir(parents=True, exist_ok=True)
        except FileExistsError:
            raise InputError("is a file; the results need a folder", source=os.fspath(p),
                             field=self.field) from None
        except OSError as exc:
            raise EnvironmentFault("create the results folder", p, exc) from None
        self._lock()
        try:
            self._check_and_clear(force=force, keep=set(keep))
        except BaseException:
            self.release()
            raise

    def _files(self) -> list[str]:
        out = []
        for root, _dirs, files in os.walk(self.path):
            rel = Path(root).relative_to(self.path)
            for f in files:
                name = (rel / f).as_posix()
                if name in _OWN or (f.startswith(".") and f.endswith(".tmp")):
                    continue
                out.append(name)
        return sorted(out)

    def _check_and_clear(self, *, force: bool, keep: set[str]) -> None:
        doc = self._manifest()
        own = set(doc["files"]) if doc else set()
        self._previous = sorted(own)
        # the files a command keeps (a study's store) are checked by it, record by record
        foreign = [f for f in self._files() if f not in own and f not in keep]
        if foreign and not force:
            more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
            raise InputError(f"the folder holds files rotoropt did not write ({', '.join(foreign[:3])}"
                             f"{more}); choose an empty folder or give --force (then only "
                             "rotoropt's own files are replaced)", source=os.fspath(self.path),
                             field=self.field)
        # the files of the earlier run go first: no old summary or point_k/ survives (with
        # force, a summary.json that is not in the manifest goes too: it would pass for ours)
        if force and "summary.json" in foreign:
            own.add("summary.json")
        for name in sorted(own - keep):
            f = self.path / name
            try:
                if f.is_file() or f.is_symlink():
                    f.unlink()
            except OSError as exc:
                raise EnvironmentFault("remove an earlier result", f, exc) from None
        self._prune_dirs()
        for stray in self.path.rglob(".*.tmp"):  # a writer killed by SIGKILL
            with contextlib.suppress(OSError):
                stray.unlink()
        self.written = [n for n in keep if (self.path / n).exists()]
        self._save_manifest("running")

    def _prune_dirs(self) -> None:
        for d in sorted((d for d in self.path.rglob("*") if d.is_dir()),
                        key=lambda d: len(d.parts), reverse=True):
            with contextlib.suppress(OSError):
                d.rmdir()  # only empty ones

    # ------------------------------------------------------------------ writing

    def _save_manifest(self, status: str) -> None:
        doc = {"tool": "rotoropt", "version": __version__, "status": status,
               "files": sorted(set(self.written))}
        # bookkeeping: written after a Ctrl-C too (abort), and not a file of the manifest
        atomicfile.atomic_write_text(self.path / MANIFEST_NAME, json.dumps(doc, indent=1) + "\n",
                                     bookkeeping=True, what="write the manifest")

    def note(self, path: str | os.PathLike) -> None:
        """A file about to be written in this folder: list it in the manifest first."""
        try:
            rel = Path(os.path.abspath(path)).relative_to(Path(os.path.abspath(self.path)))
        except ValueError:
            return
        name = rel.as_posix()
        if name not in self.written:
            self.written.append(name)
            self._save_manifest("running")

    def finish(self) -> None:
        self._save_manifest("complete")
        self.release()

    def abort(self, keep: Iterable[str] = ()) -> None:
        """Remove what this run wrote (but ``keep``): nothing may look like a result."""
        keep = set(keep)
        for name in list(self.written):
            if name in keep:
                continue
            with contextlib.suppress(OSError):
                (self.path / name).unlink()
            self.written.remove(name)
        self._prune_dirs()
        with contextlib.suppress(EnvironmentFault):
            self._save_manifest("interrupted")
        self.release()

    def release(self) -> None:
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                (self.path / LOCK_NAME).unlink()
            self._lock_fd = None


def check_out_arg(out: str | os.PathLike | None, field: str = "--out") -> None:
    """Refuse ``--out ''`` (it would write into the working directory) and a path that is a
    file; the command line checks this first, before anything is loaded or solved."""
    if out is None:
        return
    if not os.fspath(out).strip():
        raise InputError("is empty; give a folder name", field=field, value=os.fspath(out))
    if Path(out).exists() and not Path(out).is_dir():
        raise InputError("is a file; the results need a folder", source=os.fspath(out),
                         field=field)


def results_folder(out: str | os.PathLike | None, name: str) -> Path:
    """The folder a run writes: ``out`` if given, else ``results/<name>`` here."""
    return Path(out) if out is not None else Path("results") / name


@contextlib.contextmanager
def open_folder(path: str | os.PathLike, *, force: bool = False, keep: Iterable[str] = (),
                field: str = "--out") -> Iterator[OutputFolder]:
    """Open a results folder for one run; the block writes through the atomic writer.

    On normal exit the manifest says ``complete``; on an exception (Ctrl-C, kill, an
    error) the files written in the block are removed (but ``keep``) and the lock is
    released.
    """
    check_out_arg(path, field)
    folder = OutputFolder(Path(path), field)
    keep = tuple(keep)
    folder.open(force=force, keep=keep)
    atomicfile.register_hook(folder.note)
    try:
        yield folder
    except BaseException:
        atomicfile.register_hook(folder.note, remove=True)
        folder.abort(keep)
        raise
    atomicfile.register_hook(folder.note, remove=True)
    folder.finish()
