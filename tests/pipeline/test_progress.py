"""Progress as one updating terminal line or plain log lines (the module needs no bpy)."""

import io

import pytest

from qd_addon.pipeline.progress import Progress, duration, progress_line, time_left


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_durations():
    assert [duration(s) for s in (0, 7.4, 59.6, 754, 3723, None, float("inf"), -3)] == [
        "0:00",
        "0:07",
        "1:00",
        "12:34",
        "1:02:03",
        "--:--",
        "--:--",
        "0:00",
    ]
    assert time_left(10.0, 0, 5) is None and time_left(10.0, 2, 5) == 15.0
    assert progress_line(12, 342, 7, 192) == "frame 12 of 342  0:07 elapsed  3:12 left"
    assert progress_line(1, 9, 0, None, "preparing") == "preparing frame 1 of 9  0:00 elapsed  --:-- left"
    assert progress_line(2, 9, 7, 192, "rendering", 0.384) == (
        "rendering frame 2 of 9  0:07 elapsed  3:12 left  38% of the frame"
    )
    assert [progress_line(1, 1, 0, 0, rendered=r).split("left  ")[1] for r in (1.0, 0.004, 0.0)] == [
        "100% of the frame",
        "<1% of the frame",
        "0% of the frame",
    ]


def test_one_updating_line_on_a_terminal():
    stream, clock = io.StringIO(), Clock()
    progress = Progress(3, stream=stream, terminal=True, clock=clock)
    for seconds in (2, 2, 2):
        clock.now += seconds
        progress.frame_done()
    progress.finish()
    assert stream.getvalue() == (
        "\rframe 1 of 3  0:02 elapsed  0:04 left"
        "\rframe 2 of 3  0:04 elapsed  0:02 left"
        "\rframe 3 of 3  0:06 elapsed  0:00 left\n"
    )


def test_a_shorter_line_covers_the_longer_one_before():
    stream, clock = io.StringIO(), Clock()
    progress = Progress(2, stream=stream, terminal=True, clock=clock)
    clock.now += 4000
    progress.frame_done()
    clock.now += 1
    progress.frame_done()
    first, second = stream.getvalue().split("\r")[1:]
    assert len(second) == len(first) and second.rstrip() == "frame 2 of 2  1:06:41 elapsed  0:00 left"


def test_plain_lines_in_a_log_at_most_every_interval_and_the_last():
    stream, clock = io.StringIO(), Clock()
    progress = Progress(10, stream=stream, terminal=False, clock=clock, log_interval=10.0)
    for _ in range(10):
        clock.now += 3
        progress.frame_done()
    progress.finish()
    lines = stream.getvalue().split("\n")
    assert "\r" not in stream.getvalue() and lines[-1] == ""
    assert [line.split("  ")[0] for line in lines[:-1]] == [
        "frame 1 of 10",
        "frame 5 of 10",
        "frame 9 of 10",
        "frame 10 of 10",
    ]


def test_held_frames_cost_nothing_in_the_time_left():
    stream, clock = io.StringIO(), Clock()
    progress = Progress(4, weights=[1, 0, 0, 1], stream=stream, terminal=False, clock=clock, log_interval=0)
    clock.now += 5
    assert progress.frame_done().endswith("0:05 left")  # one rendered frame of two: 5 s more
    clock.now += 0.01
    assert progress.frame_done().endswith("0:05 left")


def test_bad_input():
    with pytest.raises(ValueError, match="whole number"):
        Progress(-1)
    with pytest.raises(ValueError, match="weights must be 2"):
        Progress(2, weights=[1])
    progress = Progress(1, stream=io.StringIO(), terminal=False)
    for fraction in (1.5, -0.1, float("nan")):
        with pytest.raises(ValueError, match="fraction of the frame"):
            progress.frame_done(fraction)
    assert progress.done == 0
    assert progress.frame_done(0.25).endswith("25% of the frame")
    with pytest.raises(ValueError, match="already done"):
        progress.frame_done()


def test_a_progress_line_reads_back():
    """What a background render's parent reads (pipeline.background): the phase and the frames."""
    from qd_addon.pipeline.progress import parse_line

    assert parse_line(progress_line(12, 342, 7, 192, "rendering", 0.384)) == ("rendering", 12, 342)
    assert parse_line(progress_line(3, 9, 0, None, "baking the web twin:")) == ("baking the web twin:", 3, 9)
    assert parse_line(progress_line(1, 1, 0, 0)) == (None, 1, 1)
    assert [parse_line(line) for line in ("encoding the movie", "wrote frame 1 of 2", "")] == [None, None, None]
