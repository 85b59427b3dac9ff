"""Progress bars per stage on stderr (tqdm), or nothing at all."""

from __future__ import annotations

import sys


class Progress:
    """tqdm bars per stage, or nothing (``enabled=False``)."""

    def __init__(self, enabled: bool):
        self.enabled = bool(enabled)

    def bar(self, total: int, desc: str):
        if not self.enabled:
            return _NoBar()
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit="", file=sys.stderr, dynamic_ncols=True, leave=True)

    def note(self, text: str) -> None:
        if self.enabled:
            print(text, file=sys.stderr, flush=True)


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        pass
