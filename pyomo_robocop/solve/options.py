"""Ipopt options: checked before a run, then written to the run's own Ipopt options file.

An AMPL driver takes on its command line only the keywords in its own table: 3.14's upstream driver knows every
Ipopt option, 3.11's a subset (it stops at ``sb`` or ``print_timing_statistics``), and a 3.11 driver compiled
against a 3.14 library (``benchmarks/ipopt314_driver.py``) reports 3.14 but keeps 3.11's table.  The options file
is read by Ipopt itself, which knows all of its options, whatever the driver; so every option goes there, and the
command line only names the file.  For a 3.11 library, options named since 3.14 get their 3.11 names.

Before that, :func:`check_options` refuses what Ipopt would refuse with an unhelpful exit (or silently
misread): a name that is not an identifier, a value that is not a number or a word (an options-file line is
``name value``: a space in a value would split it), and — where the executable documents its options
(:func:`~pyomo_robocop.solve.executable.option_catalogue`) — an unknown name, a word for a numeric option, a
number outside the option's range or a word that is not one of its values.
"""

from __future__ import annotations

import math
import re
from typing import Any

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.solve.executable import (
    IpoptExecutable,
    OptionSpec,
    option_catalogue,
    undocumented_option_error,
)

# options that appeared after Ipopt 3.11 and would make the 3.11 driver stop with "Unknown option"
_OPTIONS_SINCE_3_14 = {"max_wall_time": "max_cpu_time"}
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_WORD = re.compile(r"[^\s\"'#]+\Z")


class IpoptOptionError(RobocopError, ValueError):
    """An Ipopt option name or value that Ipopt would not take; the message names the option."""


def check_options(
    options: dict[str, Any], exe: IpoptExecutable, against_catalogue: bool = True, time_limit: float | None = None
) -> dict[str, str]:
    """``options`` as the options-file text of each value (``str(value)``), renamed for ``exe``'s version;
    raises :class:`IpoptOptionError` naming the first option Ipopt would not take (module docstring).
    ``against_catalogue=False`` skips asking the executable (for options the package itself sets);
    ``time_limit`` is the caller's run's, of which asking the executable takes at most a quarter."""
    out: dict[str, str] = {}
    catalogue = option_catalogue(exe, time_limit) if options and against_catalogue else None
    for name, value in options.items():
        if not isinstance(name, str) or not _NAME.match(name):
            raise IpoptOptionError(f"Ipopt option name {name!r} is not an option name (letters, digits, '_')")
        text = _value_text(name, value)
        if exe.version < (3, 14):
            name = _OPTIONS_SINCE_3_14.get(name, name)
        if catalogue is not None:
            _check_against(name, text, catalogue, exe)
        out[name] = text
    return out


def options_file_text(options: dict[str, str]) -> str:
    """The Ipopt options file for checked ``options``: one ``name value`` line each."""
    return "".join(f"{name} {value}\n" for name, value in options.items())


def _value_text(name: str, value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        hint = " (Ipopt's switches take 'yes' or 'no')" if isinstance(value, bool) else ""
        raise IpoptOptionError(f"Ipopt option {name}={value!r}: the value must be a number or a word{hint}")
    if isinstance(value, float) and math.isnan(value):
        raise IpoptOptionError(f"Ipopt option {name}={value!r}: the value must be a number, not NaN")
    text = str(value)
    if not _WORD.match(text):
        raise IpoptOptionError(
            f"Ipopt option {name}={value!r}: the value must be one word (no spaces, quotes or '#'), as a line "
            "of Ipopt's options file reads 'name value'"
        )
    return text


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _check_against(name: str, text: str, catalogue: dict[str, OptionSpec], exe: IpoptExecutable) -> None:
    spec = catalogue.get(name)
    if spec is None:
        complaint = undocumented_option_error(exe, name, text)
        if complaint is None:  # known to Ipopt, though not documented (e.g. sb)
            return
        close = [known for known in catalogue if known.startswith(name[:4])][:5]
        hint = f" (options starting alike: {', '.join(close)})" if close else ""
        raise IpoptOptionError(f"Ipopt option {name!r} is not an option of {exe.path}{hint}; Ipopt: {complaint}")
    if spec.kind == "string":
        if spec.values and "*" not in spec.values and text not in spec.values:
            raise IpoptOptionError(
                f"Ipopt option {name}={text!r}: not one of its values ({', '.join(spec.values)})"
            )
        return
    number = _number(text)
    if number is None or (spec.kind == "integer" and number != int(number)):
        kind = "an integer" if spec.kind == "integer" else "a number"
        raise IpoptOptionError(f"Ipopt option {name}={text!r}: the value must be {kind} ({spec.describe()})")
    if not spec.admits(number):
        raise IpoptOptionError(f"Ipopt option {name}={text!r}: outside its range {spec.describe()}")
