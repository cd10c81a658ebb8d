"""Every output directory contactnet writes goes through here: one rule, one lock.

The rule (:func:`check_output`), shared by ``analyze``, ``export-vtk``,
``ingest`` and :meth:`Dataset.to_parquet`:

* ``.``, a parent of the working directory, an input, a folder holding an
  input, or a folder inside an input directory is refused;
* a directory contactnet did not write (it has no :data:`MARKER` file, nor
  a contactnet manifest) is never deleted or replaced, even with
  ``overwrite=True``, unless it is empty;
* a previous contactnet output of the same kind is replaced only with
  ``overwrite=True``, and atomically: the new one is built complete beside
  it, renamed into place, and only then is the old one removed.

:func:`atomic_directory` applies the rule under an exclusive lock on the
output (:func:`output_lock`), so two writers of one output never interleave:
the second fails with :class:`OutputLockedError`. Each temporary directory
records its writer's pid and host in its marker; the next writer of the same
output removes the temporaries of writers that are dead (:func:`clean_stale`).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fnmatch
import glob
import json
import logging
import os
import shutil
import socket
import sys
import uuid
from pathlib import Path

from ._version import __version__
from .errors import OutputError, OutputLockedError

__all__ = [
    "MARKER",
    "atomic_directory",
    "check_output",
    "clean_stale",
    "output_kind",
    "output_lock",
]

log = logging.getLogger(__name__)

#: Name of the file that marks a directory as written by contactnet.
MARKER = ".contactnet-output"


def _writer_record(kind: str) -> dict:
    return {
        "kind": kind,
        "contactnet_version": __version__,
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


def write_marker(directory: Path, kind: str) -> None:
    (Path(directory) / MARKER).write_text(json.dumps(_writer_record(kind)) + "\n")


def _read_marker(directory: Path) -> dict | None:
    try:
        rec = json.loads((Path(directory) / MARKER).read_text())
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) else None


def output_kind(directory) -> str | None:
    """``"report"``, ``"vtk"``, ``"dataset"`` for a contactnet output, else ``None``.

    A dataset written before output markers existed is still recognised by
    its manifest (``frames.parquet`` with contactnet metadata).
    """
    directory = Path(directory)
    rec = _read_marker(directory)
    if rec is not None and isinstance(rec.get("kind"), str):
        return rec["kind"]
    from .tables import MANIFEST, is_manifest

    if is_manifest(directory / MANIFEST):
        return "dataset"
    return None


def _input_paths(text) -> list[Path]:
    """The paths an input names, resolved: the path itself, or the files a glob pattern
    matches (a recursive ``**`` pattern: the folder it starts from, read as a whole)."""
    pattern = str(text)
    if not glob.has_magic(pattern):
        return [Path(text).resolve()]
    if "**" in pattern:
        root = Path(pattern.split("**", 1)[0] or ".")
        return [root.resolve()]
    return [Path(p).resolve() for p in glob.glob(pattern)]


def _matches(where: Path, text) -> bool:
    """Whether the output path ``where`` is one a glob input would match (next time)."""
    pattern = str(text)
    return glob.has_magic(pattern) and fnmatch.fnmatch(str(where), os.path.abspath(pattern))


def check_output(out, *, kind: str, overwrite: bool = False, inputs=()) -> Path:
    """Refuse an output that would put a file at risk (see the module docstring).

    Returns ``out`` as a :class:`~pathlib.Path`. Raises
    :class:`~contactnet.errors.OutputError` naming the reason.
    """
    out = Path(out)
    where = out.resolve()
    cwd = Path.cwd().resolve()
    if where == cwd or where in cwd.parents:
        raise OutputError(
            f"Cannot write a {kind} to '{out}': it is the current directory or one of its "
            "parents. Name a new directory for the output."
        )
    for text in inputs:
        # A glob input is the files it matches, like files named one by one: an output
        # beside them is fine, one that would be matched itself is not.
        if _matches(where, text):
            raise OutputError(
                f"Cannot write a {kind} to '{out}': the input pattern '{text}' matches it. "
                "Name a directory apart from the inputs."
            )
        for inp in _input_paths(text):
            if inp == where or where in inp.parents:
                raise OutputError(
                    f"Cannot write a {kind} to '{out}': it holds the input '{text}'. "
                    "Name a directory apart from the inputs."
                )
            if inp.is_dir() and inp in where.parents:
                raise OutputError(
                    f"Cannot write a {kind} to '{out}': it lies inside the input directory "
                    f"'{text}'. Name a directory apart from the inputs."
                )
    if out.is_symlink():
        raise OutputError(
            f"Cannot write a {kind} to '{out}': it is a symbolic link. Name a directory."
        )
    if not out.exists():
        return out
    if not out.is_dir():
        raise OutputError(f"Cannot write a {kind} to '{out}': it exists and is not a directory.")
    if not any(out.iterdir()):
        return out
    found = output_kind(out)
    if found is None:
        raise OutputError(
            f"Cannot write a {kind} to '{out}': it is a non-empty directory that is not a contactnet "
            f"{kind} nor any contactnet output (it has no {MARKER} file). contactnet never deletes or replaces such a "
            "directory, even with overwrite=True. Name another directory."
        )
    if found != kind:
        raise OutputError(
            f"Cannot write a {kind} to '{out}': it holds a contactnet {found}. "
            "Name another directory."
        )
    if not overwrite:
        raise OutputError(
            f"A contactnet {kind} already exists at '{out}'. Pass overwrite=True to replace it."
        )
    return out


def _lock_fd(fd: int) -> bool:
    if sys.platform == "win32":  # no fcntl; a platform check, which type checkers follow
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def lock_path(out: Path) -> Path:
    return out.parent / f".{out.name}.lock"


@contextlib.contextmanager
def output_lock(out):
    """Hold an exclusive lock on the output ``out`` (a ``.NAME.lock`` file beside it).

    Fails at once with :class:`~contactnet.errors.OutputLockedError` when
    another process holds it. The lock is an OS lock on an open file
    (``flock``), so it is released when its holder exits, even by ``kill -9``.
    """
    out = Path(out)
    path = lock_path(out)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        if not _lock_fd(fd):
            try:
                holder = json.loads(os.read(fd, 4096) or b"{}")
            except ValueError:
                holder = {}
            os.close(fd)
            who = (
                f" (pid {holder.get('pid')} on {holder.get('host')})" if holder.get("pid") else ""
            )
            raise OutputLockedError(
                f"Another contactnet process{who} is writing '{out}' right now. Wait for it to finish, "
                "or write to another directory."
            )
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder removed the file as we opened it: lock the new one
    try:
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(_writer_record("lock")).encode())
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale(out) -> list[Path]:
    """Remove what dead writers of ``out`` left beside it; return what was removed.

    Call with the lock held. A temporary ``.NAME.tmp-*`` whose marker names a
    pid on this host that is no longer running is removed; one whose writer
    is alive, on another host or unknown is left and reported (logged). A
    ``.NAME.old-*`` (a previous output a writer was replacing) is put back
    when ``out`` is missing, i.e. the writer died between its two renames,
    and removed otherwise.
    """
    out = Path(out)
    removed: list[Path] = []
    host = socket.gethostname()
    parent = out.parent if out.parent.exists() else None
    if parent is None:
        return removed
    prefix = f".{out.name}."
    for p in sorted(parent.iterdir()):
        if not p.name.startswith(prefix) or not p.is_dir() or p.is_symlink():
            continue
        rest = p.name[len(prefix) :]
        if rest.startswith("tmp-"):
            rec = _read_marker(p) or {}
            pid = rec.get("pid")
            if (
                rec.get("host") == host
                and isinstance(pid, int)
                and pid != os.getpid()
                and not _pid_alive(pid)
            ):
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
                log.info("removed %s, left by writer pid %s that is no longer running", p, pid)
            else:
                log.warning(
                    "left %s in place: its writer (pid %s on %s) may still be running; remove it by "
                    "hand if no contactnet process is writing '%s'",
                    p,
                    pid,
                    rec.get("host"),
                    out,
                )
        elif rest.startswith("old-"):
            if not out.exists():
                os.rename(p, out)
                log.warning("restored %s from %s (its writer died while replacing it)", out, p)
            else:
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
    return removed


@contextlib.contextmanager
def atomic_directory(out, *, kind: str, overwrite: bool = False, inputs=()):
    """Yield a hidden sibling directory of ``out``; on success it replaces ``out``.

    The output rule (:func:`check_output`) is applied under the output lock,
    stale temporaries of dead writers are removed, and the directory gets the
    :data:`MARKER` file. An exception inside the block removes the sibling and
    leaves ``out`` as it was (absent, or the previous version). Replacing an
    existing ``out`` takes two renames; between them ``out`` is briefly
    absent, and the old version is kept as ``.NAME.old-*`` until the new one
    is in place (a writer killed there has it put back by the next one).
    """
    out = Path(out)
    check_output(out, kind=kind, overwrite=overwrite, inputs=inputs)
    out.parent.mkdir(parents=True, exist_ok=True)
    with output_lock(out):
        clean_stale(out)
        check_output(out, kind=kind, overwrite=overwrite, inputs=inputs)
        tmp = out.parent / f".{out.name}.tmp-{uuid.uuid4().hex}"
        tmp.mkdir()
        old = None
        try:
            write_marker(tmp, kind)
            yield tmp
            if out.exists():
                old = out.parent / f".{out.name}.old-{uuid.uuid4().hex}"
                os.rename(out, old)
            os.rename(tmp, out)
        except BaseException:
            if old is not None and old.exists() and not out.exists():
                os.rename(old, out)  # the new one did not go in: put the old one back
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
