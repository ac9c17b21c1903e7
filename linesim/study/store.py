"""The results store of a study: one SQLite file in the study's folder, plus Parquet.

``runs`` has a row per (scenario, replication): the seed, the run's key (a hash of its
resolved layout, seed and horizon: a resumed sweep skips only runs whose key matches and
whose status is ``complete``), status (``complete`` | ``failed``), the error (traceback
text), the wall time, the worker, the resolved factor values (JSON, and a column
``factor:<path>`` each), the selected KPIs (a column each, named by the KPI path) and the
run's whole KPI dict (JSON).  Each run is committed as it finishes, so an interrupted sweep
keeps everything that finished.  Only the sweep's client process writes this file.
"""

from __future__ import annotations

import json
import math
import sqlite3
from pathlib import Path
from typing import Any

import pandas as pd

STORE_FILE = "study.sqlite"
FACTOR_PREFIX = "factor:"

_FIXED = ["scenario", "replication", "seed", "key", "status", "error", "wall_time",
          "worker", "finished", "factors", "kpis"]


def _q(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


class StudyStore:
    """The SQLite results store of a study folder (created if missing)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(str(self.path), timeout=60)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute(
            "CREATE TABLE IF NOT EXISTS runs (scenario TEXT NOT NULL, replication INTEGER NOT "
            "NULL, seed INTEGER NOT NULL, key TEXT NOT NULL, status TEXT NOT NULL, error TEXT, "
            "wall_time REAL, worker TEXT, finished TEXT, factors TEXT, kpis TEXT, "
            "PRIMARY KEY (scenario, replication))")
        self._db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
        self._db.commit()

    def _columns(self) -> list[str]:
        return [r[1] for r in self._db.execute("PRAGMA table_info(runs)")]

    def _ensure(self, names: list[str]) -> None:
        have = set(self._columns())
        for n in names:
            if n not in have:
                self._db.execute(f"ALTER TABLE runs ADD COLUMN {_q(n)} REAL")

    def set_meta(self, **items: Any) -> None:
        self._db.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)",
                             [(k, json.dumps(v, default=str)) for k, v in items.items()])
        self._db.commit()

    def meta(self) -> dict[str, Any]:
        return {k: json.loads(v) for k, v in self._db.execute("SELECT key, value FROM meta")}

    def complete(self) -> dict[tuple[str, int], str]:
        """(scenario, replication) -> run key of every complete run."""
        return {(s, int(r)): k for s, r, k in self._db.execute(
            "SELECT scenario, replication, key FROM runs WHERE status = 'complete'")}

    def record(self, rec: dict[str, Any], kpi_values: dict[str, float]) -> None:
        """Write (or replace) one run's row and commit."""
        factors = rec.get("factors") or {}
        flat = {**{FACTOR_PREFIX + p: v for p, v in factors.items()}, **kpi_values}
        # factor values that are not numbers (policy names...) are stored as text
        flat = {k: (v if isinstance(v, int | float) and not isinstance(v, bool) else
                    (float(v) if isinstance(v, bool) else json.dumps(v) if
                     not isinstance(v, str) else v)) for k, v in flat.items()}
        self._ensure(list(flat))
        row = {"scenario": rec["scenario"], "replication": rec["replication"],
               "seed": rec["seed"], "key": rec["key"], "status": rec["status"],
               "error": rec.get("error"), "wall_time": rec.get("wall_time"),
               "worker": rec.get("worker"), "finished": rec.get("finished"),
               "factors": json.dumps(factors, default=str),
               "kpis": None if rec.get("kpis") is None else json.dumps(
                   rec["kpis"], default=_json_default),
               **flat}
        cols = ", ".join(_q(c) for c in row)
        self._db.execute(f"INSERT OR REPLACE INTO runs ({cols}) VALUES "
                         f"({', '.join('?' * len(row))})", list(row.values()))
        self._db.commit()

    def runs(self) -> pd.DataFrame:
        """Every row of ``runs`` as a DataFrame (scenario, replication order)."""
        df = pd.read_sql_query("SELECT * FROM runs ORDER BY scenario, replication", self._db)
        return df

    def export_parquet(self, path: str | Path) -> Path:
        """The ``runs`` table as Parquet (without the whole-KPI JSON column)."""
        path = Path(path)
        df = self.runs().drop(columns=["kpis"])
        for c in df.columns:
            if df[c].dtype == object:
                df[c] = df[c].astype("string")
        tmp = path.with_name(path.name + ".tmp")
        df.to_parquet(tmp, index=False)
        tmp.replace(path)
        return path

    def close(self) -> None:
        self._db.close()


def _json_default(o: Any) -> Any:
    try:
        f = float(o)
    except (TypeError, ValueError):
        return str(o)
    return None if math.isnan(f) else f
