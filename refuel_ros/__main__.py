"""`python -m refuel_ros` is the `refuel` command."""
import sys

from .cli import main

sys.exit(main())
