"""Progress per stage on stderr: tqdm bars, one line per finished stage, or nothing.

``Progress(True)`` draws bars; ``Progress("lines")`` (the command line's
``--no-progress``) prints one line when a stage ends, with its count and
time, which reads well in a log file; ``Progress(False)`` prints nothing.
"""

from __future__ import annotations

import sys
import time

MODES = ("bars", "lines", "off")


class Progress:
    """tqdm bars per stage, one line per finished stage (``"lines"``), or nothing (``False``)."""

    def __init__(self, enabled: bool | str):
        if isinstance(enabled, str):
            if enabled not in MODES:
                raise ValueError(f"progress must be one of {', '.join(MODES)}, got {enabled!r}")
            self.mode = enabled
        else:
            self.mode = "bars" if enabled else "off"

    @property
    def enabled(self) -> bool:
        return self.mode != "off"

    def bar(self, total: int, desc: str):
        if self.mode == "off":
            return _NoBar()
        if self.mode == "lines":
            return _LineBar(total, desc)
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


class _LineBar(_NoBar):
    """Counts like a bar; prints ``desc: n of total in T s[, postfix]`` once, when the stage ends."""

    def __init__(self, total: int, desc: str):
        self.total, self.desc, self.n, self.postfix = total, desc, 0, ""
        self.t0 = time.perf_counter()
        self.closed = False

    def update(self, n: int = 1) -> None:
        self.n += n

    def set_postfix_str(self, s: str) -> None:
        self.postfix = s

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        tail = f", {self.postfix}" if self.postfix else ""
        print(f"{self.desc}: {self.n} of {self.total} in {time.perf_counter() - self.t0:.1f} s{tail}",
              file=sys.stderr, flush=True)

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self.closed = True  # an interrupted stage did not finish: no line
