"""``blender --command qd``: the extension's command line (Blender's ``register_cli_command``, 4.2
and newer). ``qd render [options]`` is the lesson renderer, with render_movie.py's options and
exit statuses; ``qd --help`` lists the subcommands; no subcommand, or one it does not know, is
bad input (one line, exit status 2). Messages name the command as it was typed.
"""

import os
import sys

from .cli import one_line

NAME = "qd"
SUBCOMMANDS = {"render": "render a lesson: a movie, a still, frames, a web twin or a farm bundle"}
COMMAND_FLAGS = ("-c", "--command")  # Blender's own spellings of its --command option


def typed(argv=None):
    """The command as the user typed it, from Blender's arguments (``argv``, default sys.argv):
    'blender --command qd', or 'blender -c qd'."""
    argv = sys.argv if argv is None else argv
    binary = os.path.basename(argv[0]) if argv and argv[0] else "blender"
    flag = next(
        (argv[n] for n in range(1, len(argv) - 1) if argv[n] in COMMAND_FLAGS and argv[n + 1] == NAME), "--command"
    )
    return f"{binary} {flag} {NAME}"


def usage(command):
    lines = [f"usage: {command} SUBCOMMAND [options]", "", "subcommands:"]
    lines += [f"  {name:<8} {text} ({command} {name} --help lists its options)" for name, text in SUBCOMMANDS.items()]
    return "\n".join(lines)


def execute(argv):
    """The command's body, given the arguments after ``qd``; its exit status."""
    command = typed()
    if argv and argv[0] in ("-h", "--help"):
        print(usage(command))
        return 0
    if not argv or argv[0] not in SUBCOMMANDS:
        given = f"unknown subcommand {argv[0]!r}" if argv else "no subcommand"
        print(
            one_line(f"{command}: error: {given}: expected {', '.join(SUBCOMMANDS)} (see {command} --help)"),
            file=sys.stderr,
        )
        return 2
    from . import render

    try:
        return render.main(argv[1:], program=f"{command} {argv[0]}")
    except SystemExit as done:  # argparse's --help: a status for Blender to exit with, not an error
        return done.code if isinstance(done.code, int) else 0
