"""Declarative validation of settings dataclasses, and their dict round trip: the project's one mechanism.

A package of its own, below every other (it imports only the standard library), because both `pepper_sim` and
`vae` validate their configs with it and neither may import the other. Each field carries its rule in its
metadata; the rules run on construction, so an instance is always valid::

    from dataclasses import dataclass
    from validation import Validated, checked, choice, integer, number, optional

    @dataclass(frozen=True)
    class Settings(Validated):
        error = MyPackageError                                           # the package's ValueError subclass

        size: int = checked(8, integer(1, 64))                          # an integer in 1..64
        rate: float = checked(1e-3, number(0.0, 1.0, low_open=True))    # a finite number in (0, 1]
        mode: str = checked("fast", choice("fast", "slow"))
        limit: int | None = checked(None, optional(integer()))          # None or an integer in 1..1000000

        def check(self) -> None:                                         # optional: rules across fields
            self.require(self.size % 2 == 0, "size", "must be even")

Rules: `integer(low=1, high=1_000_000)` (bools refused), `number(low, high, low_open=False, high_open=False)` (finite,
int or float, bools refused), `POSITIVE` and `NON_NEGATIVE` (finite numbers > 0, >= 0), `numbers(count, low, high,
...)` (a list or tuple of that many; stored as a tuple of floats), `choice(*options)`, `boolean()`, `optional(rule)`
(None or the rule), and `Rule(test, text, convert)` for anything else (``text`` says what ``test`` requires, "must
be ..."; ``convert`` normalises an accepted value, e.g. ``tuple`` or an array). A required field is
``checked(REQUIRED, rule)``; ``factory=`` gives a default factory instead. Fields with mutable annotations (``list``)
trip ruff's RUF009: annotate them ``tuple`` and convert with ``tuple``.

`shaped(template)` checks the structure of plain JSON data: a type or tuple of types (``float`` accepts finite ints
and floats, never bools), ``{"key": template, ...}`` (exactly these keys; a key ending in ``?`` may be absent),
``{str: template}`` (any string keys),
``[template]`` (a list of), ``Any`` (anything). `parse_json` reads untrusted JSON text with a nesting bound and
finite numbers only; `excerpt` cuts a value for an error line.

`Validated` (a mixin for dataclasses, frozen or not) provides:

- construction errors ``Class.field: VALUE is invalid (RULE)`` of the class attribute ``error``, the package's own
  `ValueError` subclass (`pepper_sim.errors.PepperSimError`, `vae.errors.ConfigError`, ...); a subclass that names
  none is refused when it is defined;
- ``to_dict()``: the fields as a JSON-ready dict (`dataclasses.asdict`);
- ``from_dict(data, source)``: build from a mapping; errors are prefixed by ``source`` (a file, a section):
  ``SOURCE: Class.field: VALUE is invalid (RULE)``, ``SOURCE: unknown field Class.key (known: [...])``,
  ``SOURCE: missing field Class.name``;
- the class attribute ``retired``, ``{name: former default}`` of deleted fields: ``from_dict`` drops such a key
  when it holds the former default (files written before the deletion still load) and refuses any other value;
- the class attribute ``introduced``, ``{name: value}`` of fields added later: ``from_stored`` (for files the
  project wrote, e.g. a checkpoint's config) gives a field its file lacks the value that reproduces the file's
  behaviour, where ``from_dict`` (for what a person writes) gives it the default.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import MISSING, asdict, dataclass, field, fields
from typing import Any, ClassVar, Self

REQUIRED = MISSING  # ``checked(REQUIRED, rule)``: the field has no default
_RULE = "rule"  # the metadata key of a field's rule
MAX_JSON_DEPTH = 64  # the project's own files nest at most 8 levels
EXCERPT_CHARS = 60  # of a value in an error line


def excerpt(value: Any, limit: int = EXCERPT_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters (an error line never prints a whole document)."""
    if isinstance(value, str | bytes) and len(value) > 4 * limit:
        value = value[: 4 * limit]  # repr of a huge string is never built
    elif isinstance(value, list | tuple | dict) and len(value) > limit:
        return f"<{type(value).__name__} of {len(value)} items>"
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _depth_ok(doc: Any, max_depth: int) -> bool:
    """Whether ``doc`` (parsed JSON) nests at most ``max_depth`` lists and objects (iterative: no recursion)."""
    stack = [(doc, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict | list):
            if depth > max_depth:
                return False
            stack.extend((v, depth + 1) for v in (value.values() if isinstance(value, dict) else value))
    return True


def parse_json(text: str, source: str, error: type[ValueError], max_depth: int = MAX_JSON_DEPTH) -> Any:
    """Parse untrusted JSON text: NaN, Infinity, numbers beyond float range, integers of more than 4300 digits and
    nesting deeper than ``max_depth`` are one ``error`` naming ``source``."""
    def finite(text: str) -> float:
        number = float(text)
        if not math.isfinite(number):
            raise error(f"{source}: not valid JSON (number {text[:20]} beyond the float range)")
        return number

    def constant(name: str) -> None:
        raise error(f"{source}: not valid JSON ({name} is not a number)")

    too_deep = error(f"{source}: not valid JSON (nested more than {max_depth} levels deep)")
    try:
        doc = json.loads(text, parse_float=finite, parse_constant=constant)
    except error:
        raise
    except RecursionError:  # deeper than the interpreter's stack
        raise too_deep from None
    except json.JSONDecodeError as exc:
        raise error(f"{source}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise error(f"{source}: not valid JSON ({str(exc)[:80]})") from None
    if not _depth_ok(doc, max_depth):
        raise too_deep
    return doc


def conforms(value: Any, template: Any) -> bool:
    """Whether plain JSON data ``value`` has the structure ``template`` (see the module's docstring)."""
    if template is Any:
        return True
    if template is float:
        return _real(value)
    if isinstance(template, type | tuple):
        return isinstance(value, template) and not (isinstance(value, bool) and bool not in (
            template if isinstance(template, tuple) else (template,)))
    if isinstance(template, list):
        return isinstance(value, list) and all(conforms(v, template[0]) for v in value)
    if isinstance(template, dict):
        if not isinstance(value, dict):
            return False
        if set(template) == {str}:
            return all(isinstance(k, str) and conforms(v, template[str]) for k, v in value.items())
        fields = {k.removesuffix("?"): t for k, t in template.items()}
        required = {k for k in template if not k.endswith("?")}
        return (required <= set(value) <= set(fields)
                and all(conforms(v, fields[k]) for k, v in value.items()))
    raise TypeError(f"not a structure template: {template!r}")


def shaped(template: Any, text: str) -> Rule:
    """A value of the structure ``template`` (`conforms`); ``text`` says it ("must be ...")."""
    return Rule(lambda v: conforms(v, template), text)


def _same(value: Any) -> Any:
    return value


@dataclass(frozen=True)
class Rule:
    """A field's constraint: ``test`` accepts a value, ``text`` says the rule ("must be ..."), ``convert``
    normalises an accepted value (e.g. ``tuple``)."""

    test: Callable[[Any], bool]
    text: str
    convert: Callable[[Any], Any] = _same


def _real(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _interval(low: float, high: float, low_open: bool, high_open: bool) -> tuple[Callable[[Any], bool], str]:
    """A test of a finite number in the range, and the range in interval notation (e.g. ``(0.0, 10.0]``)."""
    def test(v: Any) -> bool:
        return _real(v) and (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    return test, f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"


def integer(low: int = 1, high: int = 1_000_000) -> Rule:
    """An integer (not a bool) in low..high."""
    return Rule(lambda v: isinstance(v, int) and not isinstance(v, bool) and low <= v <= high,
                f"must be an integer in {low}..{high}")


def number(low: float, high: float, *, low_open: bool = False, high_open: bool = False) -> Rule:
    """A finite int or float (not a bool) between low and high, each end closed unless said open."""
    test, interval = _interval(low, high, low_open, high_open)
    return Rule(test, f"must be a finite number in {interval}")


def numbers(count: int, low: float, high: float, *, low_open: bool = False, high_open: bool = False) -> Rule:
    """A list or tuple of ``count`` numbers, each as `number`; stored as a tuple of floats."""
    test, interval = _interval(low, high, low_open, high_open)
    return Rule(lambda v: isinstance(v, tuple | list) and len(v) == count and all(map(test, v)),
                f"must be {count} numbers in {interval}", lambda v: tuple(float(x) for x in v))


POSITIVE = number(0.0, math.inf, low_open=True, high_open=True)  # a finite number > 0
NON_NEGATIVE = number(0.0, math.inf, high_open=True)  # a finite number >= 0


def choice(*options: Any) -> Rule:
    """One of ``options`` (of the same type: 1 is not True)."""
    return Rule(lambda v: any(v == o and type(v) is type(o) for o in options), f"must be one of {options}")


def boolean() -> Rule:
    """True or false (not 0 or 1)."""
    return Rule(lambda v: isinstance(v, bool), "must be true or false")


def optional(rule: Rule) -> Rule:
    """None, or a value satisfying ``rule``."""
    return Rule(lambda v: v is None or rule.test(v), f"{rule.text}, or null",
                lambda v: None if v is None else rule.convert(v))


def checked(default: Any, rule: Rule, *, factory: Callable[[], Any] | None = None) -> Any:
    """A dataclass field with ``default`` (`REQUIRED`: none; ``factory``: a default factory) validated by ``rule``."""
    if factory is not None:
        return field(default_factory=factory, metadata={_RULE: rule})
    return field(default=default, metadata={_RULE: rule})


class Validated:
    """Mixin of dataclasses whose fields are `checked`: validation on construction, ``to_dict``, ``from_dict``."""

    error: ClassVar[type[ValueError]]
    retired: ClassVar[dict[str, Any]] = {}
    introduced: ClassVar[dict[str, Any]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        error = getattr(cls, "error", None)
        if not (isinstance(error, type) and issubclass(error, ValueError)):
            raise TypeError(f"{cls.__name__}: a Validated class names its package's ValueError subclass as `error`")

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            rule = f.metadata.get(_RULE)
            if rule is not None:
                value = getattr(self, f.name)
                self.require(rule.test(value), f.name, rule.text)
                object.__setattr__(self, f.name, rule.convert(value))
        self.check()

    def check(self) -> None:
        """Rules across fields (after every field's own rule passed); subclasses override it and call `require`."""

    def require(self, ok: bool, name: str, rule: str) -> None:
        """Raise ``error`` "Class.name: VALUE is invalid (rule)" unless ``ok``."""
        if not ok:
            raise self.error(f"{type(self).__name__}.{name}: {excerpt(getattr(self, name))} is invalid ({rule})")

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict."""
        return asdict(self)  # type: ignore[call-overload]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> Self:
        """Build from a mapping; every error names ``source``, the field and the value."""
        name = cls.__name__
        if not isinstance(data, Mapping):
            raise cls.error(f"{source}: {name} must be a mapping, got {type(data).__name__}")
        data = dict(data)
        for key, former in cls.retired.items():
            if key in data:
                value = data.pop(key)
                if not (value == former and isinstance(value, bool) == isinstance(former, bool)):
                    raise cls.error(f"{source}: {name}.{key}: {excerpt(value)} is invalid (the setting was removed; "
                                    f"only its former default {former!r} is accepted)")
        known = [f.name for f in fields(cls)]  # type: ignore[arg-type]
        unknown = sorted(map(str, set(data) - set(known)))
        if unknown:
            raise cls.error(f"{source}: unknown field {name}.{unknown[0][:EXCERPT_CHARS]} (known: {sorted(known)})")
        missing = [f.name for f in fields(cls)  # type: ignore[arg-type]
                   if f.name not in data and f.default is MISSING and f.default_factory is MISSING]
        if missing:
            raise cls.error(f"{source}: missing field {name}.{missing[0]}")
        try:
            return cls(**data)
        except cls.error as exc:
            raise cls.error(f"{source}: {exc}") from None

    @classmethod
    def from_stored(cls, data: Mapping[str, Any], source: str = "<dict>") -> Self:
        """`from_dict` for a file the project wrote: a field added after it was written (``introduced``) takes the
        value that file's behaviour had."""
        if not isinstance(data, Mapping):
            return cls.from_dict(data, source)
        return cls.from_dict({**cls.introduced, **data}, source)
