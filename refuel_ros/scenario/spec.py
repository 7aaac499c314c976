"""The scenario format's rules as data: each key's kind, range, unit, default and choices.

The section readers read every key through these (``Section.get``: the same checks and the
same messages as before), and ``schema.py`` turns the same tables into a JSON Schema for
editors. Rules that join keys (a tank's body must exist, fuel <= capacity, the rate within
its limits) stay in the readers; those JSON Schema can say are written beside the table as
``rules`` (JSON Schema fragments), and the test checks the schema against the loader.
"""
import math

from .fields import ITEMS_MAX, LENGTH_MAX, NAME, REQUIRED

MAYBE = object()  # a key the reader asks for only in some cases (then it must be given)


class Key:
    """One key: read with the Section method of its kind, described by ``json()``."""

    def __init__(self, kind, default=REQUIRED, doc='', schema=None, **rule):
        self.kind, self.default, self.doc, self.rule = kind, default, doc, rule
        self._schema = schema  # for raw keys: the JSON Schema of what the reader accepts

    def read(self, sec, key, **override):
        rule = dict(self.rule, **override)
        default = rule.pop('default', self.default)
        if default is MAYBE:
            default = REQUIRED
        if self.kind == 'raw':
            return sec.raw(key, default)
        if self.kind == 'name':
            return sec.name(key)
        return getattr(sec, self.kind)(key, default, **rule)

    @property
    def required(self):
        return self.default is REQUIRED

    def json(self):
        out = dict(self._schema) if self._schema else _leaf(self.kind, self.rule)
        if self.default is None:  # null is as if left out
            out = {'anyOf': [{'type': 'null'}, out]}
        doc = self.doc or self.rule.get('unit', '')
        if doc:
            out['description'] = doc
        if _plain(self.default):
            out['default'] = list(self.default) if isinstance(self.default, tuple) \
                else self.default
        return out


def _leaf(kind, rule):
    if kind == 'number':
        return number_schema(rule.get('low', -math.inf), rule.get('high', math.inf),
                             rule.get('low_open', False))
    if kind == 'vector':
        high = rule.get('high', LENGTH_MAX)
        return {'type': 'array', 'items': number_schema(-high, high), 'minItems': 3,
                'maxItems': 3}
    if kind == 'string':
        out = {'type': 'string', 'minLength': 1}
        if rule.get('choices'):
            out['enum'] = list(rule['choices'])
        return out
    if kind == 'name':
        return {'type': 'string', 'pattern': '^' + NAME_PATTERN + '$'}
    if kind == 'flag':
        return {'type': 'boolean'}
    raise ValueError(f'a raw key needs its schema ({kind})')


def number_schema(low=-math.inf, high=math.inf, low_open=False):
    out = {'type': 'number'}
    if math.isfinite(low):
        out['exclusiveMinimum' if low_open else 'minimum'] = low
    if math.isfinite(high):
        out['maximum'] = high
    return out


def _plain(value):
    """A default worth writing into the schema (JSON has no inf and no None)."""
    if value is REQUIRED or value is MAYBE or value is None:
        return False
    if isinstance(value, float):
        return math.isfinite(value)
    return isinstance(value, (bool, int, str, tuple, list)) and value != {}


class Block:
    """A mapping of keys (``keys``: name -> Key, Block or Items) with no other keys allowed;
    ``rules``: JSON Schema fragments for what joins its keys; ``optional``: it may be left
    out."""

    def __init__(self, keys, optional=False, rules=(), doc=''):
        self.keys, self.optional, self.rules, self.doc = dict(keys), optional, rules, doc

    required = property(lambda self: not self.optional)

    def json(self):
        out = {'type': ['object', 'null'] if self.optional else 'object',
               'additionalProperties': False,
               'properties': {k: v.json() for k, v in self.keys.items()}}
        needed = [k for k, v in self.keys.items() if v.required]
        if needed:
            out['required'] = needed
        if self.rules:
            out['allOf'] = list(self.rules)
        if self.doc:
            out['description'] = self.doc
        return out


class Items:
    """A non-empty list of mappings of one Block (at most ITEMS_MAX)."""

    def __init__(self, block, optional=False, doc=''):
        self.block, self.optional, self.doc = block, optional, doc

    required = property(lambda self: not self.optional)

    def json(self):
        out = {'type': 'array', 'items': self.block.json(), 'minItems': 1,
               'maxItems': ITEMS_MAX}
        if self.doc:
            out['description'] = self.doc
        return out


class Variant(Block):
    """A mapping whose allowed keys depend on one key's value (a shape's ``type``):
    ``cases``: value -> (required keys, allowed keys)."""

    def __init__(self, keys, by, cases, **kwargs):
        super().__init__(keys, **kwargs)
        self.by, self.cases = by, cases

    def json(self):
        out = super().json()
        out['required'] = [self.by]  # the rest: by case
        out['allOf'] = out.get('allOf', []) + [
            {'if': {'properties': {self.by: {'const': value}}},
             'then': {'required': list(needed),
                      'propertyNames': {'enum': [self.by, *allowed]}}}
            for value, (needed, allowed) in self.cases.items()]
        return out


def number(default=REQUIRED, low=-math.inf, high=math.inf, unit='', low_open=False, doc=''):
    return Key('number', default, doc, low=low, high=high, unit=unit, low_open=low_open)


def vector(default=REQUIRED, unit='m', high=None, doc=''):
    return Key('vector', default, doc, unit=unit, high=LENGTH_MAX if high is None else high)


def string(default=REQUIRED, choices=None, doc=''):
    return Key('string', default, doc, choices=choices)


def name(doc=''):
    return Key('name', doc=doc)


def flag(default=False, doc=''):
    return Key('flag', default, doc)


def raw(schema, default=REQUIRED, doc=''):
    return Key('raw', default, doc, schema=schema)


def direction(default=REQUIRED, doc='', unit='direction'):
    """A direction (stack axes), made a unit vector by the reader; not zero."""
    out = vector(default, unit=unit, high=1e3, doc=doc or 'direction (stack axes)')
    out._schema = dict(out.json(), **NOT_ZERO)
    out._schema.pop('description', None)
    out._schema.pop('default', None)
    return out


NOT_ZERO = {'not': {'items': {'const': 0}}}  # some component is not 0


def numbers(count, low, high, doc=''):
    """The JSON Schema of a list of count numbers in [low, high]."""
    out = {'type': 'array', 'items': number_schema(low, high), 'minItems': count,
           'maxItems': count}
    if doc:
        out['description'] = doc
    return out


def present(key):
    """JSON Schema: key is given."""
    return {'required': [key]}


def equals(key, value):
    """JSON Schema: key is given and equals value."""
    return {'required': [key], 'properties': {key: {'const': value}}}


NAME_PATTERN = NAME.pattern
