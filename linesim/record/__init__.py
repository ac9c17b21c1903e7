"""Event log, state traces, the results store (SQLite, Parquet export) and KPIs."""

from linesim.record.kpi import compute_kpis, state_shares, utilisation
from linesim.record.log import SCHEMA, EventLog
from linesim.record.store import RESULTS_FILE, export_parquet, read_store, write_store

__all__ = [
    "RESULTS_FILE", "SCHEMA", "EventLog", "compute_kpis", "export_parquet", "read_store",
    "state_shares", "utilisation", "write_store",
]
