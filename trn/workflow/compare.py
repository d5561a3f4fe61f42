"""A sweep's child runs side by side: the overrides that vary between them, their status, key metrics."""

from __future__ import annotations

import pandas as pd

from trn.tracking.store import PARENT_TAG


def shown_columns(table: pd.DataFrame, metrics: list[str] | None) -> list[str]:
    """The columns to print: job, the varying overrides, status and the chosen metrics the table has (all
    of its metrics when none is chosen or none of the chosen ones is there)."""
    cols = list(table.columns)
    fixed, rest = cols[: cols.index("status") + 1], [c for c in cols[cols.index("status") + 1 :] if c != "run_id"]
    chosen = [m for m in (metrics or []) if m in rest]
    return fixed + (chosen or rest)


def latest_sweep(client) -> str:
    """The run id of the most recently started sweep (parent) run in the store."""
    runs = []
    for exp in client.search_experiments():
        runs += client.search_runs([exp.experiment_id], "tags.`trn.role` = 'sweep'", max_results=50,
                                   order_by=["attributes.start_time DESC"])  # fmt: skip
    if not runs:
        raise LookupError(
            f"no sweep (multirun) in the store {client.tracking_uri}; run one with `python -m trn.run -m ...`"
        )
    return max(runs, key=lambda r: r.info.start_time).info.run_id


def children(client, parent: str) -> list:
    exp = client.get_run(parent).info.experiment_id
    runs = client.search_runs([exp], f"tags.`{PARENT_TAG}` = '{parent}'", max_results=10_000)
    return sorted(runs, key=lambda r: int(r.data.tags.get("trn.job_num", 0)))


def _overrides(run) -> dict[str, str]:
    pairs = [o.split("=", 1) for o in run.data.tags.get("trn.overrides", "").split() if "=" in o]
    return {k.lstrip("+~"): v for k, v in pairs}


def sweep_table(client, parent: str, metrics: list[str] | None = None) -> pd.DataFrame:
    """One row per child: job number, the overrides that differ between children, status, metrics
    (the given ones first, then every other metric all children have)."""
    runs = children(client, parent)
    if not runs:
        raise LookupError(f"run {parent} has no child runs: is it a sweep's parent run?")
    over = [_overrides(r) for r in runs]
    varying = sorted({k for o in over for k in o if len({oo.get(k) for oo in over}) > 1})
    common = set.intersection(*(set(r.data.metrics) for r in runs))
    metrics = list(dict.fromkeys([*(metrics or []), *sorted(common)]))
    rows = []
    for r, o in zip(runs, over, strict=True):
        row = {"job": int(r.data.tags.get("trn.job_num", -1))}
        row.update({k: o.get(k) for k in varying})
        row["status"] = r.info.status
        row.update({m: r.data.metrics.get(m) for m in metrics})
        row["run_id"] = r.info.run_id
        rows.append(row)
    return pd.DataFrame(rows)
