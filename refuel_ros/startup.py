"""The `refuel` console script: cli.main behind the one-line check of what it imports."""
import sys

from .dependencies import missing


def refuel():
    """The `refuel` command: cli.main, which imports numpy, scipy, yaml and mcap first."""
    try:
        from .cli import main
    except ModuleNotFoundError as exc:
        line = missing(exc, 'refuel')
        if line is None:
            raise
        print(line, file=sys.stderr)
        return 2
    return main()
