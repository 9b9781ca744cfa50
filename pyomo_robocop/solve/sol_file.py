"""A ``.sol`` file read straight into arrays and loaded as Pyomo loads it, for the runner's usual case.

Pyomo's ``.sol`` reader (``ReaderFactory(ResultsFormat.sol)``) builds a ``SolverResults`` object with one dict
per variable and row, and ``model.solutions.load_from`` walks them again through the writer's symbol map: on
the 5-mass chain (2720 variables, 2700 rows with duals) that is ~40 ms of a one-shot solve, more than Ipopt's
process takes outside its iterations.  :func:`load_sol_fast` reads the numbers with numpy and loads them in the
same order with the same rules — the variables' stale flags marked first, every active import suffix cleared,
``dual`` from the file's duals, the other import suffixes from the file's suffix sections, fixed variables left
alone, and no point at all for the solve results that give Pyomo's reader no solution (unbounded, 300–399, and
failures, 500–599) — whenever the model's import suffixes are among :data:`SUFFIXES` (what Ipopt writes).  It
returns None, and the caller uses Pyomo's reader, for anything else (other import suffixes, the ``vbtol``
options form, a file it cannot parse).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.base.suffix import active_import_suffix_generator
from pyomo.core.staleflag import StaleFlagManager

from pyomo_robocop._pyomo_compat import fill_map

SUFFIXES = frozenset({"dual", "ipopt_zL_out", "ipopt_zU_out"})  # the import suffixes this reader loads


def no_point(code: int) -> bool:
    """Whether Pyomo's reader returns no solution for the ``.sol``'s solve result ``code`` (unbounded, failure)."""
    return 300 <= code <= 399 or 500 <= code <= 599


def load_sol_fast(model: pe.Block, text: str, variables: list, rows: list) -> bool | None:
    """Load the ``.sol`` ``text`` into ``model`` (``variables`` and ``rows`` in the file's order); returns
    whether a point was loaded, or None when this reader does not take the file or the model's suffixes (the
    model is then untouched).  Raises ``ValueError`` when the counts do not match ``variables``/``rows``."""
    suffixes = dict(active_import_suffix_generator(model))
    if not set(suffixes) <= SUFFIXES:
        return None
    parsed = _parse(text)
    if parsed is None:
        return None
    duals, x, code, sections = parsed
    if len(x) != len(variables):
        raise ValueError(f"it holds {len(x)} variable values, the .nl file has {len(variables)}")
    if no_point(code):
        return False
    if "dual" in suffixes and len(duals) != len(rows):
        raise ValueError(f"it holds {len(duals)} duals, the .nl file has {len(rows)} rows")
    StaleFlagManager.mark_all_as_stale()
    for suffix in suffixes.values():
        suffix.clear_all_values()
    for var, value in zip(variables, x.tolist()):
        if not var.fixed:
            var.set_value(value, skip_validation=True)
    if "dual" in suffixes:
        fill_map(suffixes["dual"], zip(rows, duals.tolist()))
    for name, (kind, entries) in sections.items():
        key = name[0].lower() + name[1:]
        if key in suffixes and kind in (0, 1):
            owners = variables if kind == 0 else rows
            fill_map(suffixes[key], ((owners[i], value) for i, value in entries))
    return True


def _parse(text: str) -> tuple[np.ndarray, np.ndarray, int, dict] | None:
    """(duals, x, solve result code, {suffix name: (kind, [(index, value)])}) of a ``.sol`` text, or None
    when it is not in the form this reader takes."""
    lines = text.split("\n")
    try:
        at = next(i for i, line in enumerate(lines) if line.strip() == "Options")
        nopts = int(lines[at + 1])
        if nopts > 4:  # the form with vbtol: Pyomo's reader
            return None
        z = [int(lines[at + 2 + k]) for k in range(nopts + 4)]
        m, n = z[nopts + 1], z[nopts + 3]
        start = at + 2 + nopts + 4
        numbers = lines[start : start + m + n]
        if len(numbers) != m + n:
            return None
        values = np.array(numbers, dtype=float)
        rest = [line for line in lines[start + m + n :] if line.strip()]
        code = 0
        if rest:
            head = rest[0].split()
            if head[0] != "objno" or len(head) != 3:
                return None
            code = int(head[2])
            rest = rest[1:]
        sections = _suffix_sections(rest)
    except (ValueError, IndexError, StopIteration):
        return None
    return values[:m], values[m:], code, sections


def _suffix_sections(lines: list[str]) -> dict[str, tuple[int, list[tuple[int, Any]]]]:
    """The suffix sections after the ``objno`` line (blank lines already dropped), as Pyomo's reader reads
    them: ``suffix kind n namelen tablen tabline``, the name, ``tabline`` table lines, ``n`` entries."""
    sections = {}
    k = 0
    while k < len(lines):
        head = lines[k].split()
        if head[0] != "suffix":  # a section after all suffixes (e.g. kestrel's): nothing to load
            break
        kind, count, tabline = int(head[1]), int(head[2]), int(head[5])
        name = lines[k + 1].strip()
        convert = float if kind & 4 else int
        body = lines[k + 2 + tabline : k + 2 + tabline + count]
        if len(body) != count:
            raise ValueError("a suffix section ends early")
        entries = [(int(idx), convert(value)) for idx, value in (entry.split()[:2] for entry in body)]
        sections[name] = (kind & 3, entries)
        k += 2 + tabline + count
    return sections
