"""`python -m refuel_ros` is the `refuel` command."""
import sys

from .startup import refuel

if __name__ == '__main__':  # not again in a worker process that imports it
    sys.exit(refuel())
