"""An output that grows as cases finish, and tells a re-run which cases it already holds.

``path`` ending in ``.csv``: one CSV file, a row appended per finished case.  Otherwise a Parquet dataset:
the folder ``path`` (``.parquet`` by convention), one file per finished case (``part-<key>.parquet``), read
back as one table by ``pandas.read_parquet(path)``.  Either way the rows are the sweep table's (the case's
parameters, status, objective, …, ``key``) without the Result objects; with ``results=True`` each case's full
Result is also written as ``<path stem>.results/<key>.json`` (:meth:`~pyomo_robocop.results.Result.save`), so a
re-run can give them back.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd

from pyomo_robocop.batch.cases import SweepError
from pyomo_robocop.results import Result


class Store:
    def __init__(self, path: str | Path, results: bool):
        self.path = Path(path)
        self.csv = self.path.suffix == ".csv"
        self.results_dir = self.path.with_name(self.path.stem + ".results") if results else None
        if self.csv:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        else:
            if self.path.exists() and not self.path.is_dir():
                raise SweepError(f"output={str(path)!r} is a file; a Parquet output is a folder (or use .csv)")
            self.path.mkdir(parents=True, exist_ok=True)
            _require_parquet()
        if self.results_dir is not None:
            self.results_dir.mkdir(parents=True, exist_ok=True)

    def finished(self) -> pd.DataFrame:
        """The rows already written (empty when none), one per key (the last one written wins)."""
        if self.csv:
            table = pd.read_csv(self.path) if self.path.exists() and self.path.stat().st_size else pd.DataFrame()
        else:
            parts = sorted(self.path.glob("part-*.parquet"))
            table = pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True) if parts else pd.DataFrame()
        if table.empty or "key" not in table:
            return pd.DataFrame()
        return table.drop_duplicates("key", keep="last").set_index("key", drop=False)

    def result(self, key: str) -> Result | None:
        if self.results_dir is None or not (self.results_dir / f"{key}.json").exists():
            return None
        return Result.load(self.results_dir / f"{key}.json")

    def append(self, row: dict[str, Any], result: Result | None) -> None:
        if self.results_dir is not None and result is not None:
            result.save(self.results_dir / f"{row['key']}.json")
        frame = pd.DataFrame([row])
        if self.csv:
            self._check_header(list(frame.columns))
            frame.to_csv(
                self.path, mode="a", header=not self.path.exists() or not self.path.stat().st_size, index=False
            )
        else:
            frame.to_parquet(self.path / f"part-{row['key']}.parquet", index=False)

    def _check_header(self, columns: list[str]) -> None:
        if not self.path.exists() or not self.path.stat().st_size:
            return
        header = list(pd.read_csv(self.path, nrows=0).columns)
        if header != columns:
            raise SweepError(
                f"output {str(self.path)!r} has the columns {header}, this sweep writes {columns}: "
                "a CSV output holds one sweep's cases (use another path)"
            )


def _require_parquet() -> None:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise SweepError(
            "a Parquet output needs pyarrow (pip install 'pyomo-robocop[distributed]'); or give a .csv path"
        ) from None
