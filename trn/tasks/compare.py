"""``python -m trn.run task=compare parent=<run id>`` (``make compare``): a sweep's child runs in one table --
the overrides that vary, status and the headline metrics (`compare.metrics`) printed, every metric saved as CSV."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from trn.config import job_dir
from trn.tracking import store
from trn.workflow.compare import latest_sweep, shown_columns, sweep_table


def run(cfg: DictConfig, tracker, parent: str | None = "latest", metrics: list[str] | None = None,
        tracking_uri: str | None = None, output: str | None = None) -> dict[str, float]:  # fmt: skip
    client = store.client_for(store.resolve_uri(tracking_uri or cfg.logger.get("tracking_uri")
                                                or f"sqlite:///{cfg.paths.output_dir}/mlflow.db"))  # fmt: skip
    parent_id = latest_sweep(client) if parent in (None, "latest") else str(parent)
    chosen = list(metrics) if metrics else None
    table = sweep_table(client, parent_id, chosen)
    shown = shown_columns(table, chosen)
    print(f"sweep {parent_id}: {len(table)} runs")
    print(table[shown].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    hidden = len(table.columns) - len(shown) - 1  # run_id
    if hidden:
        print(f"({hidden} more columns in the CSV; `compare.metrics=[a,b]` picks what is printed)")
    out = Path(output) if output else job_dir() / "compare.csv"  # fmt: skip
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False)
    print(f"-> {out}")
    tracker.log_artifact(out)
    return {"runs": float(len(table)), "finished": float((table["status"] == "FINISHED").sum())}
