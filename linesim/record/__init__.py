"""Event log, state traces, the results store (SQLite, Parquet export) and KPIs."""

from linesim.record.log import SCHEMA, EventLog

__all__ = ["SCHEMA", "EventLog"]
