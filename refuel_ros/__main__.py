"""`python -m refuel_ros` is the `refuel` command."""
import sys

from .cli import main

if __name__ == '__main__':  # not again in a worker process that imports it
    sys.exit(main())
