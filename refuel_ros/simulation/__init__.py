"""The simulator: the composition of parts above dynamics/, environment/, actuators/ and
sensors/ (docs/design.md has the map)."""
from .adaptive import ATOL, RTOL
from .bounds import OMEGA_LIMIT
from .simulator import Simulator

__all__ = ['ATOL', 'OMEGA_LIMIT', 'RTOL', 'Simulator']
