"""Digest of every simulated result of a few fixed runs: proof that a speed-up changed nothing.

Runs, each with a fixed seed and one shared program cache:

* ``envisaged`` 8 h, kinematic fidelity (the plant benchmark's shift),
* ``envisaged`` 0.5 h, dynamic fidelity,
* ``prototype`` 1 h (kinematic),
* ``fig5_3`` (the single-robot scenario),

and digests (SHA-256) every table of each run's ``results.sqlite`` by content (its column
names and every row, each value with its SQLite storage class, so ``1`` and ``1.0`` differ;
the rows of the event-log tables in time order, ties in stored order, as
:meth:`linesim.record.EventLog.frames` sorts them), the Parquet exports (values and dtypes)
and ``kpis.json``, and the in-memory result tables (``RunResult.tables``: values, column
names and dtypes).  The declared column types and the physical row order of the store are the
store module's representation, not simulated results, and are not digested (a store written
in chunks during the run holds its rows in the order they were recorded).  A text column
counts as text whether pandas holds it as ``object`` (pandas 2) or as its ``str`` dtype
(pandas 3): the values hash alike.

Fields that measure the machine, not the simulation, are left out: ``wall_seconds`` (KPIs),
``events`` (the SimPy events the run processed: a statistic of how the model is coded, which
a refactoring that schedules fewer events changes while no result moves), the cache counters
``program_cache_hits`` / ``programs_computed`` (they depend on what the cache held before the
run), the programs' ``wall_time`` column and the ``planning_time`` of
each program's JSON (compute times measured on the machine that first computed a program: a
cache keyed by the optimisation code recomputes, and measures anew, after any change of that
code although no program changed; the plant's default compute-time model,
``repository.compute: modelled``, reads neither), and the folder of the layout file in the
``run`` table (only its name is kept, so that two checkouts compare equal).

The resolved layout that the ``run`` table stores is the run's configuration, not a result:
it is digested on its own (``config:layout``), and the rest of the ``run`` table (seed,
fidelity, versions, status) as ``sqlite:run``.  A change of the layout's structure (a new
section, a renamed key) changes ``config:layout`` while no simulated result moves, so
``--check`` reports the configuration digests for information and fails only on the
simulated results.

Run:
    PYTHONPATH=$PWD python benchmarks/compare_results.py --write /tmp/ref.json   # reference
    PYTHONPATH=$PWD python benchmarks/compare_results.py --check /tmp/ref.json   # after a change

To compare a branch with main, write the reference with main's code and check with the
branch's, over the same cache (a cache filled by other code may hold other programs)::

    git archive main | tar -x -C /tmp/base
    PYTHONPATH=/tmp/base python benchmarks/compare_results.py --cache /tmp/c.sqlite \
        --write /tmp/ref.json
    PYTHONPATH=$PWD python benchmarks/compare_results.py --cache /tmp/c.sqlite \
        --check /tmp/ref.json

``--cache`` names the shared program cache (default: a file in the system temp folder, kept
between invocations so that the reference and the check see the same stored programs).
The exit status is 1 if any simulated-result digest differs from the reference.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sqlite3
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

import linesim

#: (name, layout, run keyword arguments)
CASES: list[tuple[str, str, dict]] = [
    ("envisaged_8h_kinematic", "envisaged", {"hours": 8.0, "fidelity": "kinematic", "seed": 3}),
    ("envisaged_0.5h_dynamic", "envisaged", {"hours": 0.5, "fidelity": "dynamic", "seed": 5,
                                             "warmup": 0.1}),
    ("prototype_1h", "prototype", {"hours": 1.0, "seed": 7}),
    ("fig5_3", "fig5_3", {"seed": 11}),
]

#: Digests of a run's configuration (reported by --check, never a failure).
CONFIG_PREFIX = "config:"

#: KPI keys that measure the machine or the cache state, not the simulated plant.
MACHINE_KEYS = ("wall_seconds", "program_cache_hits", "programs_computed", "events")


def _sha(*parts: object) -> hashlib._Hash:
    h = hashlib.sha256()
    for p in parts:
        h.update(repr(p).encode())
    return h


#: Columns that measure the machine, per table (left out of the digests).
MACHINE_COLUMNS = {"programs": ("wall_time",)}
#: Fields of a JSON column that measure the machine: (table, column) -> fields.
MACHINE_FIELDS = {("programs", "program"): ("planning_time",)}
#: The time column an event-log table is ordered by (the first of these it has).
TIME_KEYS = ("start", "time", "arrived", "scanned")


def _without_machine_fields(name: str, columns: list[str], rows: list[tuple]) -> list[tuple]:
    for (table, column), fields in MACHINE_FIELDS.items():
        if table != name or column not in columns:
            continue
        i = columns.index(column)
        rows = [(*r[:i], _drop_fields(r[i], fields), *r[i + 1:]) for r in rows]
    return rows


def _drop_fields(text: object, fields: tuple[str, ...]) -> object:
    if not isinstance(text, str):
        return text
    data = json.loads(text)
    for f in fields:
        data.pop(f, None)
    return json.dumps(data, sort_keys=True)


def _content(name: str, columns: list[str], rows: list[tuple]) -> hashlib._Hash:
    """Digest of a table's content: column names, rows (values with their types) in time
    order, machine-measured columns dropped."""
    drop = set(MACHINE_COLUMNS.get(name, ()))
    keep = [i for i, c in enumerate(columns) if c not in drop]
    rows = _without_machine_fields(name, columns, rows)
    key = next((columns.index(k) for k in TIME_KEYS if k in columns), None)
    if key is not None:  # stable: ties keep their stored order; missing times last
        rows = sorted(rows, key=lambda r: (r[key] is None, r[key] if r[key] is not None else 0))
    h = _sha([columns[i] for i in keep])
    for row in rows:
        h.update(repr(tuple((type(row[i]).__name__, row[i]) for i in keep)).encode())
    return h


def digest_store(path: Path) -> dict[str, str]:
    """One digest per table of a results store (content, see the module docstring)."""
    con = sqlite3.connect(path)
    try:
        out = {}
        names = [r[0] for r in con.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")]
        for name in names:
            cur = con.execute(f'SELECT * FROM "{name}" ORDER BY rowid')
            columns = [d[0] for d in cur.description]
            rows = cur.fetchall()
            if name == "kpis":
                rows = [(k, v) for k, v in rows if k not in MACHINE_KEYS]
            elif name == "run":
                # the configuration on its own (see the module docstring)
                for k, v in rows:
                    if k == "layout":
                        out["config:layout"] = _sha(v).hexdigest()
                # the layout's file name, not the folder of the checkout
                rows = [(k, json.dumps(Path(json.loads(v)).name) if k == "source" else v)
                        for k, v in rows if k != "layout"]
            out[f"sqlite:{name}"] = _content(name, columns, rows).hexdigest()
        return out
    finally:
        con.close()


def _dtype_name(col: pd.Series) -> str:
    # pandas 3 infers text columns as its ``str`` dtype where pandas 2 keeps ``object``;
    # the values hash alike, so a text column is named one way and the digest does not
    # depend on which pandas wrote it
    text = isinstance(col.dtype, pd.StringDtype) or (
        col.dtype == object and pd.api.types.infer_dtype(col, skipna=True) in ("string", "empty"))
    return "text" if text else str(col.dtype)


def digest_frame(df: pd.DataFrame) -> str:
    """Digest of a DataFrame's columns, dtypes and values (row order included)."""
    h = _sha(list(df.columns), [_dtype_name(df[c]) for c in df.columns])
    if len(df):
        h.update(pd.util.hash_pandas_object(df, index=True).values.tobytes())
    return h.hexdigest()


def digest_run(out: Path, tables: dict[str, pd.DataFrame]) -> dict[str, str]:
    """Digests of everything a run wrote to ``out`` and returned (``tables``) that the
    simulation determines."""
    d = digest_store(out / "results.sqlite")
    for name, df in sorted(tables.items()):
        drop = [c for c in MACHINE_COLUMNS.get(name, ()) if c in df.columns]
        df = df.drop(columns=drop)
        for (table, column), fields in MACHINE_FIELDS.items():
            if table == name and column in df.columns:
                df[column] = [_drop_fields(v, fields) for v in df[column]]
        d[f"table:{name}"] = digest_frame(df)
    for pq in sorted((out / "parquet").glob("*.parquet")):
        d[f"parquet:{pq.stem}"] = digest_frame(pd.read_parquet(pq))
    kpis = json.loads((out / "kpis.json").read_text())
    for k in MACHINE_KEYS:
        kpis.pop(k, None)
    d["kpis.json"] = hashlib.sha256(json.dumps(kpis, sort_keys=True).encode()).hexdigest()
    return d


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--write", type=Path, help="write the digests to this JSON file")
    g.add_argument("--check", type=Path, help="compare the digests with this JSON file")
    ap.add_argument("--cache", type=Path,
                    default=Path(tempfile.gettempdir()) / "linesim_compare_programs.sqlite")
    ap.add_argument("--only", nargs="*", help="run only these cases (names)")
    args = ap.parse_args()
    digests: dict[str, dict[str, str]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, layout, kw in CASES:
            if args.only and name not in args.only:
                continue
            out = Path(tmp) / name
            t = time.perf_counter()
            res = linesim.run(layout, out=out, cache=args.cache, report=False, **kw)
            digests[name] = digest_run(out, res.tables)
            print(f"{name:26s} {time.perf_counter() - t:6.1f} s wall", flush=True)
    if args.write:
        args.write.write_text(json.dumps(digests, indent=1, sort_keys=True))
        print(f"wrote {sum(map(len, digests.values()))} digests to {args.write}")
        return 0
    if args.check:
        ref = json.loads(args.check.read_text())
        bad = n = config_changed = 0
        for name, d in digests.items():
            for key in sorted(set(d) | set(ref.get(name, {}))):
                a, b = d.get(key), ref.get(name, {}).get(key)
                if key.startswith(CONFIG_PREFIX):
                    if a != b:
                        config_changed += 1
                        print(f"config     {name} {key}: {a} != reference {b} "
                              "(the configuration, for information)")
                    continue
                n += 1
                if a != b:
                    bad += 1
                    print(f"DIFFERENT  {name} {key}: {a} != reference {b}")
        print(f"{n - bad}/{n} simulated-result digests identical to {args.check}"
              + ("" if bad else " (all)")
              + (f"; configuration digests changed in {config_changed} run(s)"
                 if config_changed else "; configuration identical"))
        return 1 if bad else 0
    print(json.dumps(digests, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
