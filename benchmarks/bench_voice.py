"""What --voice costs: eSpeak NG's synthesis as a ratio of real time (seconds spent per second
of speech), the median of several runs, beside the speech's duration; a request's start-up (a
new process, the library loaded, the voice checked: an empty request); the whole draft of a
lesson (keyed once, spoken, timed).

Run: .venv/bin/python -m benchmarks.bench_voice [--runs 7] [--program default]
Issue 38's target: a draft in a small fraction of the lesson's length (a ratio far below 1).
"""

import argparse
import statistics
import time

from qd_addon.pipeline import espeak, scene, voice
from qd_addon.presentation import voicing


def timed(function, runs):
    """(median seconds, result) of ``runs`` calls."""
    seconds, result = [], None
    for _ in range(runs):
        started = time.perf_counter()
        result = function()
        seconds.append(time.perf_counter() - started)
    return statistics.median(seconds), result


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--program", default="default")
    parser.add_argument("--voice", default=espeak.DEFAULT_VOICE)
    args = parser.parse_args()
    options = scene.SceneOptions(program=args.program)
    animated = scene.lesson(options)
    say = [text for text in voicing.to_say(voicing.step_words(animated.schedule, animated.cues)) if text]
    start_up, _ = timed(lambda: espeak.speak([], args.voice), args.runs)
    print(f"a request's start-up (process, library, voice): {start_up:.3f} s, median of {args.runs}")
    for copies in (1, 10):
        texts = say * copies
        seconds, (engine, rate, parts) = timed(lambda texts=texts: espeak.speak(texts, args.voice), args.runs)
        speech = sum(len(part) for part in parts) / rate
        print(
            f"{engine}, {args.voice}: {len(texts)} texts ({args.program} x{copies}), {speech:.1f} s of speech "
            f"synthesized in {seconds:.3f} s (median of {args.runs}): {seconds / speech:.4f} of real time, "
            f"{(seconds - start_up) / speech:.4f} without the start-up"
        )
    seconds, drafted = timed(lambda: voice.draft(options, args.voice), args.runs)
    print(
        f"the whole draft of {args.program} ({len(drafted.cues)} steps, keyed, spoken, timed): {seconds:.3f} s "
        f"for a lesson of {drafted.seconds:.1f} s: {seconds / drafted.seconds:.4f} of real time"
    )


if __name__ == "__main__":
    main()
