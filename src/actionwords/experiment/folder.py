"""What a finished run folder is: the ``COMPLETE`` marker, written last, just before the rename.

Kept apart from the networks and the world so that ``report`` can check a run
folder without importing MuJoCo.
"""

from __future__ import annotations

import os
from pathlib import Path

#: the marker file of a finished run folder (written last, just before the rename)
COMPLETE = "COMPLETE"


def check_run_dir(run_dir: str | os.PathLike, require_complete: bool = True) -> Path:
    path = Path(run_dir)
    if not path.exists():
        raise ValueError(f"run folder {str(path)!r} does not exist")
    if not path.is_dir():
        raise ValueError(f"{str(path)!r} is not a run folder")
    if require_complete and not (path / COMPLETE).is_file():
        raise ValueError(f"{str(path)!r} is not a finished run folder (no {COMPLETE} marker: "
                         "interrupted, still training, or not a run)")
    return path

