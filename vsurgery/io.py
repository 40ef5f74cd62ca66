"""Write results so that a run that fails or is stopped leaves nothing that looks complete.

`OutputFolder` is a run's output folder (``--out DIR``). It is opened before the work, so
that a folder that cannot be written is refused before any work starts; the run writes
into a hidden staging folder beside it (in the same parent, so on the same file system);
when the run succeeds the staging folder is swapped in by one rename, replacing the
previous run's folder whole, so no file of an earlier run stays behind. A run that fails,
or is interrupted (`vsurgery.interrupts`), leaves the target as it was. A staging folder is
locked by its run (``flock``, which ends with the process), so that the next run in the
same parent removes the staging folders of runs that were killed. A folder vsurgery wrote
holds `MARKER`; a folder that holds other files is never replaced. Files and folders get
the modes the umask gives (0644 and 0755 under umask 022).

`atomic_write` writes one file through a temporary file and a rename; `create_once` writes
one only if none is there (the cache's entries: the first writer's is the one every reader
gets).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from vsurgery import interrupts
from vsurgery.errors import InputError

#: The file that marks a folder as a vsurgery output, which a new run may replace whole.
MARKER = ".vsurgery-output"
MARKER_TEXT = "Written by vsurgery. A new run with this folder as --out replaces it whole.\n"
#: What names a staging folder: ``.<target name><STAGING><random>``, in the target's parent.
STAGING = ".vsurgery-staging-"


def to_jsonable(value: Any) -> Any:
    """Return `value` with numpy arrays and scalars, paths, tuples and sets made JSON-ready."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and not np.isfinite(value):
        return None  # JSON has no NaN or infinity
    return value


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write `data` to `path` through a temporary file in the same folder, then rename."""
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write `text` (UTF-8) to `path` through a temporary file in the same folder, then
    rename."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Call `write(temporary_path)` to write a file, then rename it to `path`; on failure
    `path` is left as it was. For writers that want a file name (meshio, numpy). The file
    gets the mode the umask gives, as a file opened for writing does."""
    path = Path(path)
    with _written_beside(path, write) as tmp:
        os.replace(tmp, path)
    return path


def create_once(path: str | Path, data: bytes) -> bool:
    """Write `data` to `path` unless a file is there already; return whether it was written.

    The file appears whole or not at all (written beside it, then hard-linked into place,
    which fails if another writer got there first). Where the file system has no hard
    links it is renamed into place, replacing what a concurrent writer left."""
    path = Path(path)
    with _written_beside(path, lambda tmp: tmp.write_bytes(data)) as tmp:
        try:
            os.link(tmp, path)
        except FileExistsError:
            return False
        except OSError as exc:
            if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
                raise
            os.replace(tmp, path)
    return True


@contextlib.contextmanager
def _written_beside(path: Path, write: Callable[[Path], object]) -> Iterator[Path]:
    """Yield a temporary file in `path`'s folder that `write` wrote, with the mode the umask
    gives; it is removed afterwards unless it was moved into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~umask())  # mkstemp makes it 0600
        yield Path(tmp)
    finally:
        Path(tmp).unlink(missing_ok=True)


def write_json(path: str | Path, data: Any) -> Path:
    """Write `data` as indented JSON to `path`, atomically."""
    return atomic_write_text(path, json.dumps(to_jsonable(data), indent=1) + "\n")


def umask() -> int:
    """Return the process's umask (read by setting it, then setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def check_output_file(path: str | Path, option: str) -> None:
    """Raise `InputError` now, before any work, if the file `path` (given as `option`)
    could not be written later: it is a folder, or a file or a folder that cannot be
    written is in the way of it."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder; give a file name")
    folder = _existing_ancestor(path.parent, option, path)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: cannot write in {folder} (permission denied)")


class OutputFolder:
    """A run's output folder: opened before the work, filled in staging, swapped in whole.

    Usage::

        with OutputFolder(out_dir) as out:           # a bad out_dir is refused here
            mesh.export(out.path("lunate.stl"))
            write_json(out.path("anatomy.json"), data)
        # here out_dir holds exactly these files; after an exception or an interrupt,
        # out_dir is as it was

    `option` names the folder in messages (``--out``). Opening refuses a target that is a
    file, a non-empty folder vsurgery did not write, or one in a place that cannot be
    written (a file in the way, no permission), each with an `InputError`.
    """

    def __init__(self, target: str | Path, option: str = "--out") -> None:
        self.given = Path(target)
        self.option = option
        self.target = Path(os.path.realpath(target))  # a link is followed, not replaced
        self._staging: Path | None = None
        self._lock: int | None = None
        self._created: list[Path] = []

    def __enter__(self) -> OutputFolder:
        try:
            with interrupts.deferred():
                self._open()
        except BaseException:
            self._discard()
            raise
        return self

    def path(self, relative: str | Path) -> Path:
        """Return where to write `relative` (a file name or sub-path) during the run."""
        if self._staging is None:
            raise RuntimeError("OutputFolder.path() outside its with-block")
        relative = Path(relative)
        if relative.is_absolute() or ".." in relative.parts or relative.name == MARKER:
            raise ValueError(f"{relative}: not a path inside the output folder")
        path = self._staging / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        with interrupts.deferred():
            if kind is None and interrupts.received() is None:
                put_back = self._swap_in()
                if interrupts.received() is None:
                    self._created = []  # published: the parents made for it stay
                else:  # the interrupt came while the folder was swapped in
                    put_back()
            self._discard()
        if kind is None and interrupts.received() is not None:
            raise KeyboardInterrupt  # swallowed by library code: the run still stops here

    def _open(self) -> None:
        where = f"{self.option} {self.given}"
        target = self.target
        if target == target.parent:
            raise InputError(f"{where}: the root of a file system cannot be an output folder")
        if target.exists() and not target.is_dir():
            raise InputError(f"{where}: exists and is not a folder")
        if Path.cwd().resolve().is_relative_to(target):
            raise InputError(f"{where}: holds the working folder; give a folder inside it")
        _existing_ancestor(self.given.parent, self.option, self.given)  # named as given
        if target.is_dir() and not written_by_vsurgery(target):
            others = sorted(p.name for p in target.iterdir())
            if others:
                shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
                raise InputError(
                    f"{where}: the folder holds files vsurgery did not write ({shown}); "
                    "give a new or empty folder (a run replaces its output folder whole)"
                )
        parent = self._make_parent(target.parent, where)
        remove_stale_staging(parent)
        try:
            staging = Path(tempfile.mkdtemp(prefix=f".{target.name}{STAGING}", dir=parent))
        except OSError as exc:
            raise InputError(
                f"{where}: cannot write in {self._as_given(parent)} ({exc.strerror})"
            ) from None
        self._staging = staging
        self._lock = os.open(staging, os.O_RDONLY)
        fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        (staging / MARKER).write_text(MARKER_TEXT)

    def _make_parent(self, parent: Path, where: str) -> Path:
        missing = []
        folder = parent
        while not folder.exists():
            missing.append(folder)
            folder = folder.parent
        for folder in reversed(missing):
            try:
                folder.mkdir()
            except OSError as exc:
                raise InputError(
                    f"{where}: cannot make the folder {self._as_given(folder)} ({exc.strerror})"
                ) from None
            self._created.append(folder)
        return parent

    def _as_given(self, folder: Path) -> Path:
        """Return `folder`, one of the target's parents, as the user's path names it."""
        given = [self.given.parent, *self.given.parent.parents]
        real = [self.target.parent, *self.target.parent.parents]
        return dict(zip(real, given, strict=False)).get(folder, folder)

    def _swap_in(self) -> Callable[[], None]:
        """Put the staging folder in the target's place (the target's own mode kept, else
        the umask's); return what puts the previous state back."""
        staging, target = self._staging, self.target
        assert staging is not None
        os.chmod(staging, target.stat().st_mode & 0o7777 if target.is_dir() else 0o777 & ~umask())
        if target.is_dir():
            _exchange(staging, target)  # the staging folder now holds the previous run's
            return lambda: _exchange(staging, target)
        os.rename(staging, target)
        return lambda: os.rename(target, staging)

    def _discard(self) -> None:
        staging, self._staging = self._staging, None
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None
        for folder in reversed(self._created):  # the parents made for a run that failed
            with contextlib.suppress(OSError):
                folder.rmdir()
        self._created = []


#: What a folder written before `MARKER` existed holds at its top: a record with this key.
_EARLIER_RECORDS = {
    "construct.json": "vsurgery",
    "anatomy.json": "vsurgery",
    "solution.json": "node_print",
}


def written_by_vsurgery(folder: Path) -> bool:
    """Whether `folder` is a vsurgery output (it holds `MARKER`, or one of the records that
    vsurgery wrote before there was one), which a new run may replace whole."""
    if (folder / MARKER).is_file():
        return True
    for name, key in _EARLIER_RECORDS.items():
        try:
            record = json.loads((folder / name).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(record, dict) and key in record:
            return True
    return False


def remove_stale_staging(parent: Path) -> list[Path]:
    """Remove the staging folders in `parent` whose run has ended (killed before it could
    clean up: no process holds their lock); return them."""
    removed = []
    for folder in sorted(parent.glob(f".*{STAGING}*")):
        try:
            fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
        except OSError:
            continue  # gone already, or not a folder
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue  # a run in progress
        shutil.rmtree(folder, ignore_errors=True)
        os.close(fd)
        removed.append(folder)
    return removed


def _existing_ancestor(folder: Path, option: str, given: Path) -> Path:
    """Return the nearest existing folder at or above `folder`, or raise `InputError` if
    a file is in the way."""
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise InputError(f"{option} {given}: {folder} is a file, not a folder")
    return folder


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> None:
    """Swap two folders by one rename (Linux ``renameat2`` with RENAME_EXCHANGE); where the
    system or the file system cannot, by three renames through a temporary name."""
    renameat2 = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if renameat2 is not None:
        if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
            return
        code = ctypes.get_errno()
        if code not in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
            raise OSError(code, os.strerror(code), str(b))
    aside = a.with_name(a.name + "-old")
    os.rename(b, aside)
    os.rename(a, b)
    os.rename(aside, a)
