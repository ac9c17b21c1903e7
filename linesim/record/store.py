"""The results store of a run: SQLite by default, with a Parquet export.

Written atomically: everything goes to a temporary file in the output folder that is renamed
into place only when complete, so an interrupted write leaves no half-written store.

Schema (one table per event-log table, see :data:`linesim.record.log.SCHEMA`, plus):

``kpis(key TEXT, value TEXT)``
    the KPI summary, one row per top-level key, JSON values;
``run(key TEXT, value TEXT)``
    the resolved configuration (``layout``), seed, horizon, versions, wall time, status;
``defects(panel, side, defect, kind, area, vertices)`` and
``programs(panel, side, accepted, reason, n_patches, predicted_duration, method, program)``.
"""

from __future__ import annotations

import json
import os
import sqlite3
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

RESULTS_FILE = "results.sqlite"


def write_store(path: str | Path, tables: Mapping[str, pd.DataFrame],
                kpis: Mapping[str, Any], run: Mapping[str, Any]) -> Path:
    """Write every table, the KPIs and the run metadata to the SQLite file ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    if tmp.exists():
        tmp.unlink()
    con = sqlite3.connect(tmp)
    try:
        # no journal and no fsync while writing: the file is a temporary one that only
        # replaces the store once complete and synced (an interrupted write leaves the old
        # store, or none)
        con.execute("PRAGMA journal_mode=OFF")
        con.execute("PRAGMA synchronous=OFF")
        for name, df in tables.items():
            df.to_sql(name, con, index=False, if_exists="replace")
        pd.DataFrame({"key": list(kpis), "value": [json.dumps(v) for v in kpis.values()]}
                     ).to_sql("kpis", con, index=False)
        pd.DataFrame({"key": list(run), "value": [json.dumps(v, default=str)
                                                   for v in run.values()]}
                     ).to_sql("run", con, index=False)
        con.commit()
    finally:
        con.close()
    with open(tmp, "rb+") as f:  # on disk before it replaces the store (one fsync)
        os.fsync(f.fileno())
    os.replace(tmp, path)
    if hasattr(os, "O_DIRECTORY"):  # and the rename itself (POSIX)
        fd = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    return path


def read_store(path: str | Path) -> tuple[dict[str, pd.DataFrame], dict[str, Any],
                                          dict[str, Any]]:
    """Read back ``(tables, kpis, run)`` from a results store."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no results store here")
    con = sqlite3.connect(path)
    try:
        names = [r[0] for r in con.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")]
        tables = {n: pd.read_sql_query(f'SELECT * FROM "{n}"', con) for n in names
                  if n not in ("kpis", "run")}
        kpis = {k: json.loads(v) for k, v in con.execute("SELECT key, value FROM kpis")}
        run = {k: json.loads(v) for k, v in con.execute("SELECT key, value FROM run")}
    finally:
        con.close()
    return tables, kpis, run


def export_parquet(tables: Mapping[str, pd.DataFrame], folder: str | Path,
                   names: tuple[str, ...] = ("events", "states")) -> list[Path]:
    """Parquet files of the named tables (the event and state tables by default)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name in names:
        target = folder / f"{name}.parquet"
        tmp = target.with_name(target.name + ".tmp")
        tables[name].to_parquet(tmp, index=False)
        os.replace(tmp, target)
        out.append(target)
    return out
