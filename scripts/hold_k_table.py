"""Print the demonstrator holding k from 1 as a table: step, q, |w| and the belt's twist.

Holding k turns the tag about k (eq. 12); at 360 degrees the regulated belt trick happens at
-1 (section 5.1, figure 3), and at 720 degrees the belt is untwisted again.
"""

import argparse
import math
import runpy
from pathlib import Path

runpy.run_path(str(Path(__file__).resolve().parents[1] / "qd_addon" / "bootstrap.py"))  # qd_addon, by its location

from qd_addon.core import Demonstrator, quat


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=360, help="number of steps (default 360)")
    parser.add_argument("--every", type=int, default=10, help="print every n-th step (default 10)")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.every < 1:
        parser.error(f"--steps and --every must be positive, got {args.steps} and {args.every}")
    demonstrator = Demonstrator()
    print(f"{'step':>5}  {'q':<36} {'w (the belt geodesic)':<26} {'|w|':>7} {'twist':>8}")
    for step in range(1, args.steps + 1):
        state = demonstrator.step("k")
        if step % args.every == 0 or demonstrator.at_minus_one:
            marker = "  belt trick at -1" if demonstrator.at_minus_one else ""
            w = "(" + ", ".join(f"{c:+.3f}" for c in state.w) + ")"
            print(
                f"{step:>5}  {quat.format_quaternion(state.q):<36} {w:<26} {math.sqrt(state.w @ state.w):7.4f} "
                f"{math.degrees(state.twist):7.1f}\u00b0{marker}"
            )


if __name__ == "__main__":
    main()
