"""Event log, state traces, the results store (SQLite, Parquet export) and KPIs."""
