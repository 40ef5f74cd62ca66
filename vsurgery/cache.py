"""Keep results that are slow to compute and never change for the same inputs.

Entries live in ``$VSURGERY_CACHE_DIR`` (default ``$XDG_CACHE_HOME/vsurgery`` or
``~/.cache/vsurgery``), one ``.npz`` file of named arrays per key; the key is a hash of
everything the result depends on, so a stale entry is never read, only left behind.
Entries are written atomically; a damaged one is computed again.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import zipfile
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from vsurgery.io import atomic_write_bytes, create_once

CACHE_ENV = "VSURGERY_CACHE_DIR"


def cache_folder() -> Path:
    """Return the folder of the cache (not created)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "vsurgery"


def content_key(parts: Iterable[bytes | str | np.ndarray]) -> str:
    """Return a hex digest of `parts` (bytes, text, arrays by their bytes and shape)."""
    digest = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            digest.update(str((part.dtype, part.shape)).encode())
            part = np.ascontiguousarray(part).tobytes()
        elif isinstance(part, str):
            part = part.encode()
        digest.update(hashlib.sha256(part).digest())
    return digest.hexdigest()[:32]


def cache_path(name: str, key: str) -> Path:
    """Return where the entry `name`-`key` is (or would be) stored."""
    return cache_folder() / f"{name}-{key}.npz"


def cached_arrays(
    name: str, key: str, compute: Callable[[], dict[str, np.ndarray]]
) -> dict[str, np.ndarray]:
    """Return the arrays stored under `name`-`key`, computing and storing them if absent.

    Where two processes compute one entry at once (a study's workers), the first stored is
    what both return: a computation that is not deterministic (fTetWild's
    meshes differ from run to run in a few elements) must not give one process two
    versions of an entry, its own and, read later, the other's."""
    path = cache_path(name, key)
    stored = _load(path)
    if stored is not None:
        return stored
    arrays = compute()
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    try:
        if create_once(path, buffer.getvalue()):
            return arrays
    except OSError:  # a read-only home gets the result, only not kept
        return arrays
    stored = _load(path)  # another process stored it first
    if stored is not None:
        return stored
    with contextlib.suppress(OSError):  # theirs is damaged: ours replaces it
        atomic_write_bytes(path, buffer.getvalue())
    return arrays


def _load(path: Path) -> dict[str, np.ndarray] | None:
    """The arrays stored at `path`, or None if there is none or it is damaged."""
    if not path.is_file():
        return None
    try:
        with np.load(path) as stored:
            return {k: stored[k] for k in stored.files}
    except (OSError, ValueError, zipfile.BadZipFile):
        return None
