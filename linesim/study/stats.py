"""Replication statistics: means, standard deviations, t confidence intervals, paired
differences to a baseline (common random numbers).

For ``n`` independent replications ``x_1..x_n`` of a KPI the mean is ``x̄``, the sample
standard deviation ``s`` (ddof = 1) and the two-sided ``1 - α`` confidence interval
``x̄ ± t_{1-α/2, n-1} s / sqrt(n)`` (Student t; the replications are independent by the
SeedSequence spawning, their KPIs approximately normal as averages over a shift).  Paired
differences ``d_r = x_{s,r} - x_{b,r}`` of a scenario ``s`` against the baseline ``b`` use
the same formula on ``d``; pairing by replication removes the variance the scenarios share
through their common random numbers.  With ``n = 1`` the interval is undefined (NaN).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats as _st

from linesim.config.study import CONFIDENCE


def t_interval(values, confidence: float = CONFIDENCE) -> dict[str, float]:
    """Mean, std, half-width and bounds of the t confidence interval of ``values``.

    NaN values (failed or empty runs) are left out; ``n`` counts the ones used.
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    mean = float(x.mean()) if n else math.nan
    std = float(x.std(ddof=1)) if n > 1 else math.nan
    if n > 1:
        half = float(_st.t.ppf(0.5 + confidence / 2, n - 1) * std / math.sqrt(n))
    else:
        half = math.nan
    return {"n": n, "mean": mean, "std": std, "half_width": half,
            "ci_low": mean - half, "ci_high": mean + half}


def summarize(runs: pd.DataFrame, kpis: list[str], scenarios: list[str],
              confidence: float = CONFIDENCE) -> pd.DataFrame:
    """Per scenario and KPI: n, mean, std, half-width, ci_low, ci_high (complete runs only).

    ``runs`` has columns ``scenario``, ``replication``, ``status`` and one column per KPI.
    """
    ok = runs[runs["status"] == "complete"] if len(runs) else runs
    rows = []
    for sc in scenarios:
        sub = ok[ok["scenario"] == sc] if len(ok) else ok
        for k in kpis:
            vals = sub[k].to_numpy(dtype=float) if len(sub) and k in sub else np.array([])
            rows.append({"scenario": sc, "kpi": k, **t_interval(vals, confidence)})
    return pd.DataFrame(rows, columns=["scenario", "kpi", "n", "mean", "std", "half_width",
                                       "ci_low", "ci_high"])


def paired_differences(runs: pd.DataFrame, kpis: list[str], scenarios: list[str],
                       baseline: str, confidence: float = CONFIDENCE) -> pd.DataFrame:
    """Scenario minus baseline, paired by replication, with its t interval per KPI.

    Only replications complete in both scenarios are paired.  ``relative`` is the mean
    difference over the baseline's mean on the same replications; ``significant`` says
    whether the interval excludes 0.
    """
    if baseline not in scenarios:
        raise ValueError(f"baseline {baseline!r} is not a scenario; expected one of {scenarios}")
    ok = runs[runs["status"] == "complete"] if len(runs) else runs
    base = ok[ok["scenario"] == baseline].set_index("replication") if len(ok) else None
    rows = []
    for sc in scenarios:
        if sc == baseline:
            continue
        sub = ok[ok["scenario"] == sc].set_index("replication") if len(ok) else None
        for k in kpis:
            if base is None or sub is None or k not in ok:
                d = np.array([])
                b = np.array([])
            else:
                reps = sorted(set(base.index) & set(sub.index))
                xs = sub.loc[reps, k].to_numpy(dtype=float)
                xb = base.loc[reps, k].to_numpy(dtype=float)
                keep = np.isfinite(xs) & np.isfinite(xb)
                d, b = xs[keep] - xb[keep], xb[keep]
            ci = t_interval(d, confidence)
            bmean = float(b.mean()) if b.size else math.nan
            rel = ci["mean"] / bmean if b.size and bmean != 0 else math.nan
            sig = bool(ci["n"] > 1 and (ci["ci_low"] > 0 or ci["ci_high"] < 0))
            rows.append({"scenario": sc, "baseline": baseline, "kpi": k, **ci,
                         "relative": rel, "significant": sig})
    return pd.DataFrame(rows, columns=["scenario", "baseline", "kpi", "n", "mean", "std",
                                       "half_width", "ci_low", "ci_high", "relative",
                                       "significant"])


def rank(summary: pd.DataFrame, kpi: str, order: str = "max") -> list[str]:
    """Scenarios ordered best first by the mean of ``kpi`` (NaN last)."""
    if order not in ("max", "min"):
        raise ValueError(f"rank order must be 'max' or 'min', got {order!r}")
    sub = summary[summary["kpi"] == kpi]
    if sub.empty:
        raise ValueError(f"rank_by KPI {kpi!r} is not in the summary; expected one of "
                         f"{sorted(summary['kpi'].unique())}")
    sub = sub.sort_values("mean", ascending=(order == "min"), na_position="last",
                          kind="stable")
    return list(sub["scenario"])
