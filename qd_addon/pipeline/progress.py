"""Progress of a long render: its phase (preparing, rendering...), frame n of N, elapsed and
the phase's time left (plain Python, no bpy).

On a terminal it is one line rewritten in place (a carriage return, padded over the line
before); in a log (a pipe or a file) it is plain lines, at most one every ``log_interval``
seconds and always the last. The time left counts work, not frames: frames given a weight
of 0 (a hold that repeats the frame before it, copied rather than rendered) cost nothing.
"""

import math
import re
import sys
import time

LOG_INTERVAL = 10.0  # seconds between two lines in a log (a background render's parent asks for every frame)
LINE = re.compile(r"(?:(?P<phase>\S.*?) )?frame (?P<done>\d+) of (?P<total>\d+)  ")


def duration(seconds):
    """'0:07', '12:34', '1:02:03' (hours only when needed); '--:--' for an unknown time."""
    if seconds is None or not math.isfinite(seconds):
        return "--:--"
    whole = max(0, round(seconds))
    hours, rest = divmod(whole, 3600)
    minutes, seconds = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{seconds:02d}" if hours else f"{minutes}:{seconds:02d}"


def time_left(elapsed, work_done, work_total):
    """The time the remaining work takes at the rate so far; None before any work is done."""
    if work_done <= 0:
        return None
    return elapsed / work_done * max(0.0, work_total - work_done)


def progress_line(done, total, elapsed, left, phase=None, rendered=None):
    """'frame 12 of 342  0:07 elapsed  3:12 left', after the ``phase`` ('rendering') if given, and
    with the fraction of the last frame ``rendered`` (0 to 1) if given: '  38% of the frame'."""
    line = f"frame {done} of {total}  {duration(elapsed)} elapsed  {duration(left)} left"
    if rendered is not None:
        line += f"  {_percent(rendered)} of the frame"
    return f"{phase} {line}" if phase else line


def parse_line(line):
    """(phase or None, frames done, frames in all) of a line ``progress_line`` wrote; None for
    another line."""
    match = LINE.match(line)
    if match is None:
        return None
    return match["phase"], int(match["done"]), int(match["total"])


def _percent(fraction):
    """A fraction as a whole percentage, '<1%' for a sliver above nothing (not 0%, which is none)."""
    percent = round(100 * fraction)
    return "<1%" if percent == 0 and fraction > 0 else f"{percent}%"


class Progress:
    """Report frames as they finish: ``Progress(total).frame_done()`` after each, ``finish()`` at the end.

    ``weights``: the work of each frame (default 1 each), ``stream`` (default stderr), ``terminal``
    (default: whether the stream is a terminal), ``clock`` (default time.monotonic),
    ``log_interval`` (default LOG_INTERVAL), ``phase``: the line's first word, what is being done.
    """

    def __init__(
        self, total, weights=None, stream=None, terminal=None, clock=time.monotonic, log_interval=None, phase=None
    ):
        if isinstance(total, bool) or not isinstance(total, int) or total < 0:
            raise ValueError(f"the frame count must be a whole number >= 0, got {total!r}")
        self.weights = [1.0] * total if weights is None else [float(weight) for weight in weights]
        if len(self.weights) != total or any(not (weight >= 0) for weight in self.weights):
            raise ValueError(f"weights must be {total} numbers >= 0")
        self.total, self.done, self.work_done = total, 0, 0.0
        self.work_total = sum(self.weights)
        self.stream = sys.stderr if stream is None else stream
        self.terminal = self._is_terminal() if terminal is None else terminal
        self.clock, self.phase = clock, phase
        self.log_interval = LOG_INTERVAL if log_interval is None else log_interval
        self.start, self.logged_at, self.width = clock(), None, 0

    def _is_terminal(self):
        try:
            return self.stream.isatty()
        except (AttributeError, ValueError):
            return False

    def frame_done(self, rendered=None):
        """One more frame finished, of which the fraction ``rendered`` (0 to 1) was rendered (None:
        not said); the line (also returned) goes to the stream when due."""
        if rendered is not None and not 0 <= rendered <= 1:
            raise ValueError(f"the fraction of the frame rendered must be 0 to 1, got {rendered!r}")
        if self.done >= self.total:
            raise ValueError(f"all {self.total} frames are already done")
        self.work_done += self.weights[self.done]
        self.done += 1
        now = self.clock()
        elapsed = now - self.start
        left = time_left(elapsed, self.work_done, self.work_total)
        line = progress_line(self.done, self.total, elapsed, left, self.phase, rendered)
        if self.terminal:
            self.stream.write("\r" + line.ljust(self.width))
            self.width = len(line)
        elif self.done == self.total or self.logged_at is None or now - self.logged_at >= self.log_interval:
            self.stream.write(line + "\n")
            self.logged_at = now
        self.stream.flush()
        return line

    def finish(self):
        """End the updating line on a terminal (a newline); nothing in a log."""
        if self.terminal and self.width:
            self.stream.write("\n")
            self.stream.flush()
            self.width = 0
