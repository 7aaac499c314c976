"""Reading one mapping of a scenario file: key paths in every message, ranges, and the
unknown keys reported (the rules every section module reads with)."""
import math
import re

from ..errors import ScenarioError, clip


# Sane physical ranges: anything outside is a typo or an attack, and past them the integrator
# leaves floating point (1e308 kg ran to NaN). The largest real cases sit far inside.
MASS_RANGE = (1e-3, 1e7)  # kg, one body or tank (the Saturn V stack was 2.9e6 kg)
LENGTH_MAX = 1e3  # m, any coordinate or dimension of a docked stack
SIZE_MIN = 1e-3  # m, smallest box edge, cylinder radius or length, sphere radius
RATE_MAX = 20.0  # rad/s per axis of the initial angular velocity (about 190 rpm)
FLOW_MAX = 1e4  # kg/s (a Saturn V F-1 engine burned 2.6e3 kg/s)
THRUST_MAX = 1e7  # N
TIME_MAX = 1e9  # s, thruster schedule times (31 years)
RAMP_MIN = 1e-3  # s: transfer.ramp_s below this is a step (0), not a ramp
DIPOLE_MAX = 1e6  # A·m² (spacecraft carry 1 to 1e3; magnetorquers of large ones 1e4)
AREA_PER_MASS_MAX = 1e3  # m²/kg of a body's largest face (solar sails flown: 3 to 15 m²/kg)
# Loading: a scenario is a small hand-written file.
FILE_MAX_BYTES = 256 << 10  # the mission files are 3 kB; PyYAML parses about 100 kB/s
NODES_MAX = 100_000  # YAML nodes after alias expansion (a "billion laughs" file has 1e9)
SHOW_CHARS = 60  # of a bad value quoted in an error message
PATH_CHARS = 200  # of a file path in an error message
ITEMS_MAX = 64  # bodies, tanks or thrusters: each one costs every step
# Names of scenarios, bodies, tanks and thrusters: they go into messages, diagnostics keys and
# log metadata, so one line and no surprises.
NAME = re.compile(r'[A-Za-z0-9_][A-Za-z0-9_.+-]{0,63}')

# --------------------------------------------------------------------------- validation helpers

REQUIRED = object()
DEG_HINT = 'angles are given in degrees in keys ending in _deg'


class Section:
    """A mapping being read: remembers its key path and reports unused keys. spec: its
    rules (spec.Block), read through ``get``; the sections and items under it get theirs."""

    def __init__(self, data, path, source, spec=None):
        self.source = source
        self.path = path
        self.spec = spec
        if not isinstance(data, dict):
            self.fail(f'must be a mapping of keys, got {type(data).__name__}')
        self.data = data
        self.used = set()

    def where(self, key=None):
        if key is None:
            return self.path or '<top level>'
        return f'{self.path}.{key}' if self.path else str(key)

    def fail(self, problem, key=None):
        raise ScenarioError(f'{self.source}: {self.where(key)}: {problem}')

    def get(self, key, **override):
        """key's value, read by the rule of this section's spec (override: a bound that
        depends on another key, such as the rate within [min_rate, max_rate])."""
        return self.spec.keys[key].read(self, key, **override)

    def reference(self, key, names, kind, kinds):
        """key's value, which must be one of names (the kind of thing named elsewhere:
        'body', 'bodies')."""
        value = self.get(key)
        if value not in names:
            self.fail(f'no {kind} named {show(value)} ({kinds}: {", ".join(names)})', key)
        return value

    def raw(self, key, default=REQUIRED):
        self.used.add(key)
        if key in self.data:
            return self.data[key]
        if default is REQUIRED:
            self.fail('missing required key', key)
        return default

    def number(self, key, default=REQUIRED, low=-math.inf, high=math.inf, unit='',
               low_open=False):
        value = self.raw(key, default)
        if value is default and default is not REQUIRED:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f'must be a number{unit and " in " + unit}, got {show(value)}', key)
        try:
            value = float(value)
        except OverflowError:
            digits = len(str(abs(value))) if abs(value).bit_length() < 14000 \
                else 'more than 4 000'  # str() of an int of over 4 300 digits raises
            self.fail(f'is too large for a number ({digits} digits)', key)
        if not math.isfinite(value):
            self.fail(f'must be finite, got {value}', key)
        if value < low or (low_open and value <= low) or value > high:
            bound = f'> {low:g}' if low_open else f'>= {low:g}'
            rng = bound if high == math.inf else f'in {"(" if low_open else "["}{low:g}, ' \
                f'{high:g}]'
            self.fail(f'must be {rng}{unit and " " + unit}, got {value:g}', key)
        return value

    def vector(self, key, default=REQUIRED, unit='m', high=LENGTH_MAX):
        value = self.raw(key, default)
        if value is default and default is not REQUIRED:
            return value
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            self.fail(f'must be a list of 3 numbers ({unit}), got {show(value)}', key)
        inner = Section({i: v for i, v in enumerate(value)}, self.where(key), self.source)
        return tuple(inner.number(i, unit=unit, low=-high, high=high) for i in range(3))

    def string(self, key, default=REQUIRED, choices=None):
        value = self.raw(key, default)
        if value is default and default is not REQUIRED:
            return value
        if not isinstance(value, str) or not value:
            self.fail(f'must be a non-empty string, got {show(value)}', key)
        if choices and value not in choices:
            self.fail(f'must be one of {", ".join(choices)}; got {show(value)}', key)
        return value

    def name(self, key):
        """A name: letters, digits and _ . + - (starting with a letter, digit or _), at most
        64 characters."""
        value = self.string(key)
        if not NAME.fullmatch(value):
            self.fail(f'must be a name of letters, digits and _ . + - (at most 64), got '
                      f'{show(value)}', key)
        return value

    def flag(self, key, default=False):
        value = self.raw(key, default)
        if not isinstance(value, bool):
            self.fail(f'must be true or false, got {show(value)}', key)
        return value

    def section(self, key, default=REQUIRED):
        value = self.raw(key, default)
        if value is None and default is not REQUIRED:  # an empty key: as if left out
            if default is None:
                return None
            value = default
        return Section(value, self.where(key), self.source, self._spec_of(key))

    def _spec_of(self, key):
        inner = self.spec.keys.get(key) if self.spec is not None else None
        return getattr(inner, 'block', inner)

    def items(self, key):
        value = self.raw(key)
        if not isinstance(value, list) or not value:
            self.fail('must be a non-empty list', key)
        if len(value) > ITEMS_MAX:
            self.fail(f'at most {ITEMS_MAX} entries, got {len(value)}', key)
        spec = self._spec_of(key)
        return [Section(v, f'{self.where(key)}[{i}]', self.source, spec)
                for i, v in enumerate(value)]

    def done(self):
        unknown = [k for k in self.data if k not in self.used]
        if not unknown:
            return
        key = unknown[0] if NAME.fullmatch(str(unknown[0])) else show(unknown[0])
        hint = f'allowed keys: {", ".join(sorted(map(str, self.used)))}'
        if f'{key}_deg' in self.used:
            hint = f'{DEG_HINT}: use {key}_deg'
        self.fail(f'unknown key ({hint})', key)


def show(value):
    """repr of a bad value for an error message, cut short (it may be anything)."""
    try:
        return clip(repr(value), SHOW_CHARS)
    except ValueError:  # an integer of more than 4300 digits (0x and 4000 f's) has no repr
        size = f' of {value.bit_length()} bits' if isinstance(value, int) else ''
        return f'<{type(value).__name__}{size}, too long to show>'
