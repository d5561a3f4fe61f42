"""The selection table of a detector scored on several suns: the mean over an `eval_detector` multirun's jobs of
each centre threshold's recall, precision and F1 over every catalog crater >= 10 px with its whole rim in the
frame, and its centre spread -- the numbers the model cards choose networks and thresholds by.

    python -m trn.eval.selection MULTIRUN_DIR [MULTIRUN_DIR ...] [--detector cnn_moon]

where MULTIRUN_DIR holds one job per sun, e.g. of `python -m trn.run -m +experiment=eval_detector task.split=train
data.datasets.train.n=100 data.datasets.train.seed=7 task.publish=false task.baseline=null '~task.also'
map.source.sun_azimuth_deg=30,120,210,300` (add `detector.center_threshold=0.3
'task.thresholds=[0.3,0.35,0.4,0.45,0.5,0.55]'` for the whole threshold sweep). Each job's metrics.json has, per
threshold t, `<detector>_at<t>_catalog_in_frame_{recall,precision,f1}` and `<detector>_at<t>_radial_std_px`.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import pandas as pd

#: the per-threshold metrics of an eval_detector job: (column, metrics.json key after "<detector>_at<t>_")
COLUMNS = (("recall", "catalog_in_frame_recall"), ("precision", "catalog_in_frame_precision"),
           ("f1", "catalog_in_frame_f1"), ("radial_std_px", "radial_std_px"))  # fmt: skip


def job_metrics(multirun: str | Path) -> list[dict]:
    """The metrics.json of each numbered job folder of a multirun, in job order; an error naming the folder when
    it has none."""
    multirun = Path(multirun)
    jobs = sorted((p for p in multirun.iterdir() if p.is_dir() and p.name.isdigit()), key=lambda p: int(p.name))
    files = [job / "metrics.json" for job in jobs]
    if not files:
        raise FileNotFoundError(f"{multirun}: no numbered job folders (not a multirun's folder?)")
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise FileNotFoundError(f"{multirun}: job(s) without metrics.json: {missing} (unfinished?)")
    return [json.loads(f.read_text()) for f in files]


def selection_table(multirun: str | Path, detector: str = "cnn_moon") -> pd.DataFrame:
    """Per centre threshold (rows, ascending): the mean over the multirun's jobs of COLUMNS, and how many jobs
    had it. An error naming the detector when no job has its threshold metrics."""
    rows = []
    for metrics in job_metrics(multirun):
        thresholds = {m.group(1) for k in metrics
                      if (m := re.fullmatch(rf"{re.escape(detector)}_at([0-9.]+)_catalog_in_frame_f1", k))}  # fmt: skip
        rows += [{"threshold": float(t), **{c: metrics.get(f"{detector}_at{t}_{key}") for c, key in COLUMNS}}
                 for t in thresholds]  # fmt: skip
    if not rows:
        raise ValueError(f"{multirun}: no '{detector}_at<t>_...' metrics in its jobs (another detector name, or "
                         f"no task.thresholds?)")  # fmt: skip
    by_threshold = pd.DataFrame(rows).groupby("threshold")
    return by_threshold.mean().assign(jobs=by_threshold.size()).reset_index()


def main(argv: list[str] | None = None) -> list[pd.DataFrame]:
    parser = argparse.ArgumentParser(prog="python -m trn.eval.selection", description=__doc__.split("\n\n")[0])
    parser.add_argument("multiruns", nargs="+", type=Path, help="eval_detector multirun folders, one job per sun")
    parser.add_argument("--detector", default="cnn_moon", help="the detector's name in the metrics (default cnn_moon)")
    args = parser.parse_args(argv)
    tables = []
    for folder in args.multiruns:
        table = selection_table(folder, args.detector)
        best = table.loc[table["f1"].idxmax()]
        print(f"{folder}: mean over its jobs, every catalog crater >= 10 px with its whole rim in the frame")
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
        print(f"best F1 {best['f1']:.4f} at threshold {best['threshold']:.2f}\n")
        tables.append(table)
    return tables


if __name__ == "__main__":
    main()
