"""Atomic file writing: a file is either its old self or complete, never half-written; claiming a path.

Every file the project writes (weights, metrics, plots, videos, reports) goes
through ``atomic_path``: the content is written to a temporary file in the
same folder, which is renamed over the target only once it is complete.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator

import numpy as np


def usual_mode(path: str | os.PathLike) -> None:
    """Give a file made by ``mkstemp`` (mode 0600) the umask's usual mode."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[str]:
    """Yield a temporary path beside ``path`` (same suffix); rename it over ``path`` on success.

    On any exception (Ctrl-C included) the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix or ".tmp")
    os.close(fd)
    try:
        yield tmp
        usual_mode(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text(path: str | os.PathLike, text: str) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)


def write_npz(path: str | os.PathLike, **arrays) -> None:
    """``np.savez`` atomically (the file keeps the name it is given)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)


def claim_path(path: str | os.PathLike) -> Path:
    """Claim ``path`` for this process at once: create the marker ``.<name>.lock`` beside it, exclusively.

    The marker holds this process's id.  Returns the marker's path (remove it with ``release_claim``);
    ``FileExistsError`` naming the other process if a live one holds the claim.  A marker left by a process
    that no longer runs (killed with SIGKILL) is taken over.
    """
    path = Path(path)
    marker = path.parent / f".{path.name}.lock"
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.lock-")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{os.getpid()}\n")
        for _ in range(2):
            try:
                os.link(tmp, marker)  # atomic, and the marker never exists without its process id
                return marker
            except FileExistsError:
                holder = _holder(marker)
                if holder is not None and _alive(holder):
                    raise FileExistsError(f"process {holder}") from None
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(marker)  # left by a process that is gone
        raise FileExistsError("another process")
    finally:
        os.unlink(tmp)


def release_claim(marker: str | os.PathLike) -> None:
    """Remove a marker made by ``claim_path`` (if it is still this process's)."""
    if _holder(Path(marker)) == os.getpid():
        with contextlib.suppress(FileNotFoundError):
            os.unlink(marker)


def _holder(marker: Path) -> int | None:
    try:
        return int(marker.read_text(encoding="utf-8").strip())
    except (OSError, ValueError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
