"""The progress line of a generation job on stderr, drawn by tqdm.

On a terminal the line is a bar redrawn in place (at most 5 times a second); elsewhere (a log
file, CI) it is a plain line every ``log_every`` seconds, without carriage returns. The job's
summary table lives in :mod:`graspsim.data.summary`.
"""

from __future__ import annotations

import os
import sys

from tqdm import tqdm

from graspsim.schema import RECORD_STATUSES

__all__ = ["Progress"]

#: Record statuses other than ok, counted after the rate when there are any.
_FLAGGED = tuple(status for status in RECORD_STATUSES if status != "ok")

_TERMINAL_FORMAT = ("{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} {rate_noinv_fmt}  "
                    "left {remaining}{postfix}")
_LOG_FORMAT = ("{desc}: {n_fmt}/{total_fmt} ({percentage:.0f}%) {rate_noinv_fmt}  "
               "left {remaining}{postfix}")


class _Bar(tqdm):
    """tqdm without its monitor thread (every update is drawn by the caller's thread)."""

    monitor_interval = 0


class _Lines:
    """A file for tqdm that turns its in-place redraws (``"\\r" + line``) into plain lines."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> None:
        line = text.strip("\r\n ")
        if line:
            self.stream.write(line + "\n")

    def flush(self) -> None:
        self.stream.flush()


def _columns(stream) -> int:
    """The terminal's width; 80 where it says none (a pseudo-terminal of size 0, as in some CI
    runners: tqdm would draw nothing there)."""
    try:
        columns = os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        columns = 0
    return columns if columns > 0 else 80


class Progress:
    """done/total, grasps per second (this run's: resumed grasps excluded), time left and the
    count of each status other than ok, on ``stream`` (default stderr).

    The bar starts at :meth:`start` or the first :meth:`update`; ``enabled=False`` prints
    nothing, notes included.
    """

    def __init__(self, total: int, done: int = 0, stream=None, enabled: bool = True,
                 log_every: float = 10.0, label: str = "generate"):
        self.total = total
        self.done = done
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.log_every = log_every
        self.counts = dict.fromkeys(_FLAGGED, 0)
        self._bar: tqdm | None = None

    def start(self) -> None:
        """Draw the bar now (it is drawn at the first update otherwise)."""
        if not self.enabled or self._bar is not None:
            return
        self._bar = _Bar(
            total=self.total, initial=self.done, desc=self.label, unit=" grasps",
            file=self.stream if self.tty else _Lines(self.stream),
            mininterval=0.2 if self.tty else self.log_every, miniters=1, smoothing=0,
            ncols=_columns(self.stream) if self.tty else None, nrows=24, leave=True,
            bar_format=_TERMINAL_FORMAT if self.tty else _LOG_FORMAT)

    def update(self, record: dict) -> None:
        """Count one finished grasp (its ``status``) and redraw when it is time to."""
        self.done += 1
        if record["status"] in self.counts:
            self.counts[record["status"]] += 1
        if not self.enabled:
            return
        self.start()
        flagged = ", ".join(f"{k} {v}" for k, v in self.counts.items() if v)
        if flagged and flagged != self._bar.postfix:
            self._bar.set_postfix_str(flagged, refresh=False)
        self._bar.update(1)

    def note(self, text: str) -> None:
        """A message on its own line (a bar on a terminal is redrawn under it)."""
        if not self.enabled:
            return
        if self._bar is not None and self.tty:
            self._bar.write(text, file=self.stream)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Draw the last state (in a log, unless it is the last line) and end the line; closing
        again does nothing."""
        if self._bar is not None:
            if not self.tty and self._bar.last_print_n == self._bar.n:
                self._bar.leave = False  # tqdm would print the same counts again
            self._bar.close()
            self.stream.flush()
