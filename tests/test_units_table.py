"""The table of usual units (uavlaunch.config.unit_table) read without
pint gives pint's result to the bit, and is up to date with pint."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from uavlaunch.config import units
from uavlaunch.config.unit_table import FACTORS

ROOT = Path(__file__).resolve().parents[1]
NUMBERS = (0.0, -0.0, 1.0, -1.0, 0.1, 0.3, 2.5, -3.75, 7.0, 10.0, 20.0, 37.2, 80.0, 123.456,
           1e-3, 2.2e-8, 4.0e5, 9.81, 1 / 3, 2 / 3, 1e12)


def _with_pint(number, source, target):
    """The conversion as pint does it (the table bypassed)."""
    saved = dict(units.FACTORS)
    units.FACTORS.clear()
    try:
        return units._convert(number, source, target, f"{number} {source}", "")
    finally:
        units.FACTORS.update(saved)


@pytest.mark.parametrize(("source", "target"), sorted(FACTORS))
def test_table_entry_is_pints_conversion_to_the_bit(source, target):
    for number in NUMBERS:
        fast = units._convert(number, source, target, f"{number} {source}", "")
        assert fast.hex() == _with_pint(number, source, target).hex(), (number, source, target)


def test_the_usual_units_need_no_pint():
    code = ("import sys\n"
            "from uavlaunch.config import load_config\n"
            "load_config('examples/pl40_class.toml')\n"
            "from uavlaunch.config.units import parse_quantity\n"
            "assert parse_quantity('1.2 dm^3/(s*bar)', 'm^3/(s*Pa)') == 1.2e-08\n"
            "assert parse_quantity('20 degC', 'K') == 293.15\n"
            "assert parse_quantity('10 bar', 'Pa') == 1e6\n"
            "print('pint' in sys.modules)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "False"


def test_unusual_units_and_errors_still_go_to_pint():
    assert units.parse_quantity("3 furlong/fortnight", "m/s") == pytest.approx(
        3 * 201.168 / (14 * 86400), rel=1e-5)
    with pytest.raises(units.QuantityError, match="got dimension"):
        units.parse_quantity("10 bar", "m")
    with pytest.raises(units.QuantityError, match="unknown unit 'blorp'"):
        units.parse_quantity("10 blorp", "m")


def test_the_table_is_up_to_date():
    spec = importlib.util.spec_from_file_location("make_unit_table",
                                                  ROOT / "tools" / "make_unit_table.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    assert tool.main(["--check"]) == 0, "run python tools/make_unit_table.py"
