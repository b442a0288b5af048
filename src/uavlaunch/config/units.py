"""Quantities at the edges: strings with units in, SI floats out.

Configuration files and the command line may write a quantity as a plain
number, taken to be in SI units already (``0.04`` for a volume means 0.04 m^3),
or as a string with a unit, such as ``"40 L"``, ``"10 bar"``, ``"20 degC"``
or ``"1.2 dm^3/(s*bar)"``. :func:`parse_quantity` turns either into a float in
the requested unit; everything inside the simulator is SI.

Units are understood by `pint`; its registry is created on first use because
building it takes a noticeable fraction of a second. The usual units (``bar``,
``mm``, ``L``, ``degC``, ``dm^3/(s*bar)``...) need no registry at all: their
conversion factors, taken from pint, are in :mod:`uavlaunch.config.unit_table`
(``tools/make_unit_table.py``), applied with pint's own arithmetic, so the
result is the same to the bit; anything else, and every error, goes to pint.
"""

from __future__ import annotations

import functools
import math
import numbers
import re
from typing import Any

from .errors import shorten
from .unit_table import FACTORS

# What each target unit measures, for error messages: "expected <this>".
_EXPECTED = {
    "Pa": "a pressure such as '10 bar' or a number in Pa",
    "m": "a length such as '80 mm' or a number in m",
    "m^2": "an area such as '5 cm^2' or a number in m^2",
    "m^3": "a volume such as '40 L' or a number in m^3",
    "K": "a temperature such as '20 degC' or a number in K",
    "rad": "an angle such as '10 deg' or a number in rad",
    "s": "a time such as '20 ms' or a number in s",
    "kg": "a mass such as '10 kg' or a number in kg",
    "m/s^2": "an acceleration such as '9.81 m/s^2' or a number in m/s^2",
    "J/(kg*K)": "a specific gas constant such as '287 J/(kg*K)' or a number in J/(kg*K)",
    "m^3/(s*Pa)": "a sonic conductance such as '2 dm^3/(s*bar)' or a number in m^3/(s*Pa)",
    "m^3/h": "a Kv flow coefficient such as '1.5 m^3/h' or a number in m^3/h",
    "gal/min": "a Cv flow coefficient such as '1.7 gal/min' or a number in US gal/min",
    "": "a plain number such as '0.8' or '80 %'",
}

# A number (decimal, exponent, or a spelled-out nan/inf) followed by an optional unit.
_NUMBER_THEN_UNIT = re.compile(
    r"""^\s*(?P<number>[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf(?:inity)?))
        \s*(?P<unit>.*?)\s*$""",
    re.VERBOSE | re.IGNORECASE,
)


class QuantityError(ValueError):
    """A value that is not a valid quantity of the expected kind.

    ``reason`` is the explanation alone; ``str()`` adds the field and value.
    """

    def __init__(self, value: Any, reason: str, field: str = "") -> None:
        self.value = value
        self.reason = reason
        self.field = field
        where = f"{field} = {shorten(value)}" if field else shorten(value)
        super().__init__(f"{where}: {reason}")


@functools.cache
def registry():
    """The module's one pint ``UnitRegistry`` (created on first call). Its
    parsed unit definitions are cached in uavlaunch's cache folder (building
    them from pint's definition file costs about 0.15 s of CPU on every
    start); without a writable folder, or if the cache cannot be used, it
    is built from the file."""
    import pint

    from .. import startup

    root = startup.cache_root()
    if root is not None:
        try:
            return pint.UnitRegistry(cache_folder=root / f"pint-{pint.__version__}")
        except Exception:  # a damaged or unreadable cache: build it afresh
            pass
    return pint.UnitRegistry()


def expected(unit: str) -> str:
    """Words for what a value in ``unit`` should look like (for messages)."""
    return _EXPECTED.get(unit, f"a quantity in {unit} or a number in {unit}")


def parse_quantity(value: Any, unit: str, field: str = "") -> float:
    """Return ``value`` as a float in ``unit`` (an SI unit, or ``""`` for a pure number).

    ``value`` may be an int or float (taken to be in ``unit`` already), a
    numeric string (``"0.5"``, also in ``unit``), a string with a unit
    (``"10 bar"``, ``"20 degC"``, ``"5 cm^2"``), or a pint Quantity.
    Raises :class:`QuantityError` (a ``ValueError``) naming ``field`` and the
    value when the value cannot be read, has the wrong dimension, or is not
    finite.
    """
    if isinstance(value, bool):
        raise QuantityError(value, f"expected {expected(unit)}, not a boolean", field)
    if isinstance(value, numbers.Real):
        try:
            si = float(value)
        except OverflowError:
            raise QuantityError(value, f"too large (expected {expected(unit)})", field) from None
    elif isinstance(value, str):
        si = _parse_string(value, unit, field)
    elif type(value).__module__.startswith("pint"):
        si = _convert(value.magnitude, str(value.units), unit, value, field)
    else:
        raise QuantityError(value, f"expected {expected(unit)}", field)
    if not math.isfinite(si):
        raise QuantityError(value, f"must be a finite number (expected {expected(unit)})", field)
    if si != 0 and not MIN_MAGNITUDE <= abs(si) <= MAX_MAGNITUDE:
        raise QuantityError(value, f"out of range: {format_si(si, unit)} (a value in SI units "
                            f"is 0 or of size {MIN_MAGNITUDE:g} to {MAX_MAGNITUDE:g})", field)
    return si


def _parse_string(text: str, unit: str, field: str) -> float:
    if len(text) > MAX_TEXT:
        raise QuantityError(text, f"too long ({len(text)} characters, at most {MAX_TEXT}); "
                            f"expected {expected(unit)}", field)
    match = _NUMBER_THEN_UNIT.match(text)
    if match is None:
        raise QuantityError(text, f"cannot read this as {expected(unit)}", field)
    if len(match["number"]) > MAX_NUMBER:
        raise QuantityError(text, f"the number has more than {MAX_NUMBER} characters; "
                            f"expected {expected(unit)}", field)
    number = float(match["number"])
    if not match["unit"]:
        return number
    source_unit = _checked_unit(match["unit"], unit, text, field)
    # Number and unit go to pint separately: offset units such as degC cannot
    # be multiplied, so pint refuses to parse "20 degC" as one expression.
    return _convert(number, source_unit, unit, text, field)


# --------------------------------------------------------------------------
# the unit grammar, checked before pint sees the text
#
#   unit     := product (("*" | "/" | " ") product)*
#   product  := (NAME | "1" | "(" unit ")") [("^" | "**") EXPONENT]
#   EXPONENT := a signed integer, 1 to MAX_POWER in size (one power, no towers)
#
# pint would evaluate any Python-like expression ("m**9**9**9" never ends,
# "L/0" divides by zero); this grammar admits only what a unit is written as.

MAX_MAGNITUDE = 1e15
"""Largest size of a quantity in SI units: no launcher quantity comes near
(1e15 Pa, m, kg...), and products of a few such values stay far from overflow."""
MIN_MAGNITUDE = 1e-30
"""Smallest size of a nonzero quantity in SI units (a valve's sonic
conductance, about 1e-8 m^3/(s*Pa), is among the smallest)."""
MAX_TEXT = 100
"""Longest quantity text read (characters)."""
MAX_NUMBER = 40
"""Longest number part (characters)."""
MAX_FACTORS = 12
"""Most unit names in one unit."""
MAX_DEPTH = 3
"""Deepest nesting of parentheses in a unit."""
MAX_POWER = 6
"""Largest power of a unit (m^6); a unit's exponent is a nonzero integer."""

_TOKEN = re.compile(
    r"\s*(?:(?P<name>[^\W\d][\w\u00b2\u00b3]*|%|\u00b0[CF]?)|(?P<one>1(?![\w.]))"
    r"|(?P<power>\^|\*\*)\s*(?P<exponent>[+-]?\d+(?![\w.]))|(?P<op>[*/()]))",
    re.UNICODE,
)


def _checked_unit(text: str, unit: str, value: Any, field: str) -> str:
    """``text`` rewritten for pint (powers as ``**``) if it follows the unit
    grammar above; else a :class:`QuantityError` saying what is wrong."""

    def bad(why: str) -> QuantityError:
        return QuantityError(value, f"cannot read the unit {text!r}: {why}; "
                             f"expected {expected(unit)}", field)

    pieces: list[str] = []
    depth = factors = 0
    after_factor = after_power = False  # what the previous token was
    pos = 0
    while pos < len(text):
        token = _TOKEN.match(text, pos)
        if token is None or token.end() == pos:
            raise bad(f"{text[pos:].strip()[:10]!r} is not part of a unit")
        pos = token.end()
        kind = token.lastgroup if token.lastgroup != "exponent" else "power"
        op = token["op"]
        if kind in ("name", "one") or op == "(":
            if after_factor:
                pieces.append("*")  # "N m" is N*m
            if op == "(":
                depth += 1
                if depth > MAX_DEPTH:
                    raise bad(f"more than {MAX_DEPTH} levels of parentheses")
                pieces.append("(")
                after_factor = after_power = False
                continue
            factors += 1
            if factors > MAX_FACTORS:
                raise bad(f"more than {MAX_FACTORS} unit names")
            pieces.append(token["name"] or "1")
            after_factor, after_power = True, False
        elif kind == "power":
            if not after_factor or after_power:
                raise bad("a power must follow a unit name or a parenthesis, "
                          "and only one (no m^2^2)")
            power = int(token["exponent"])
            if power == 0 or abs(power) > MAX_POWER:
                raise bad(f"a power must be a nonzero whole number from -{MAX_POWER} "
                          f"to {MAX_POWER} (got {token['exponent']})")
            pieces.append(f"**{power}")
            after_power = True
        elif op == ")":
            if depth == 0 or not after_factor:
                raise bad("unbalanced parentheses")
            depth -= 1
            pieces.append(")")
            after_factor, after_power = True, False
        else:  # * or /
            if not after_factor:
                raise bad(f"{op!r} must stand between two units")
            pieces.append(op)
            after_factor = after_power = False
    if depth or not after_factor:
        raise bad("unbalanced parentheses" if depth else "it ends in an operator")
    return "".join(pieces)


def _convert(number: float, source_unit: str, unit: str, value: Any, field: str) -> float:
    known = FACTORS.get((source_unit, unit))
    if known is not None:  # a usual unit: pint's own factor, without building its registry
        if len(known) == 1:
            return _tidy(float(number * known[0]))
        scale, offset, factor = known
        return _tidy(float((number * scale + offset) * factor))
    import pint

    ureg = registry()
    try:
        quantity = ureg.Quantity(number, source_unit)
        return _tidy(float(quantity.to(unit or "dimensionless").magnitude))
    except pint.DimensionalityError:
        got = ureg.Quantity(1.0, source_unit).dimensionality
        what = "a pure number" if not got else f"dimension {got}"
        reason = f"expected {expected(unit)} (got {what})"
    except (pint.PintError, ArithmeticError, LookupError, AttributeError, TypeError,
            ValueError, SyntaxError, AssertionError, RecursionError) as exc:
        # the grammar has been checked: what is left is an unknown name
        detail = " ".join(str(exc).split())
        reason = f"unknown unit {source_unit!r} ({detail[:80]}); expected {expected(unit)}"
    raise QuantityError(value, reason, field)


def _tidy(x: float) -> float:
    """Undo the rounding noise of unit conversion: "40 L" gives 0.04, not 0.04000000000000001.

    A result within 4 units in the last place of a decimal with at most 12
    significant digits is snapped to it; anything else (such as "10 deg" in
    rad) is left exactly as computed.
    """
    short = float(f"{x:.12g}")
    return short if abs(short - x) <= 4 * math.ulp(x) else x


def format_si(value: float, unit: str) -> str:
    """Format an SI value for messages: ``format_si(-0.04, "m^3") == "-0.04 m^3"``.

    Angles also show degrees: ``"1.5708 rad (90 deg)"``.
    """
    text = f"{value:.6g}" + (f" {unit}" if unit else "")
    if unit == "rad" and math.isfinite(value):
        text += f" ({math.degrees(value):.6g} deg)"
    return text
