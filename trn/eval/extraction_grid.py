"""A grid of the CNN detector's extraction parameters scored on images whose network outputs are already
computed (`task=tune_extraction`): the network runs once, each grid point only re-extracts."""

from __future__ import annotations

import itertools

import pandas as pd
from tqdm import tqdm

from trn.detect.extract import extract_craters
from trn.eval.metrics import score_images


def grid_points(grid: dict) -> list[dict]:
    """Every combination of the grid's values ({key: [values]}) as dicts."""
    keys = list(grid)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*(list(grid[k]) for k in keys))]


def sweep(probabilities: list, truth: pd.DataFrame, frames: list[int], base: dict, grid: dict, tau_px: float,
          min_diameter_px: float, min_relief: float | None, in_frame: bool) -> pd.DataFrame:  # fmt: skip
    """One row per grid point: its parameters and the score of the detections they extract."""
    rows = []
    for k, point in enumerate(tqdm(grid_points(grid), desc="extraction grid", unit="point")):
        params = {**base, **point}
        dets = {f: extract_craters(p[0], p[1], **params) for f, p in zip(frames, probabilities, strict=True)}
        size = (probabilities[0].shape[2], probabilities[0].shape[1]) if probabilities else (256, 256)
        m, _ = score_images(dets, truth, tau_px, min_diameter_px, min_relief, in_frame, size)
        scores = {s: m[s] for s in ("recall", "precision", "f1", "radial_std_px", "false_alarms")}
        rows.append({"point": k, **{key: "null" if v is None else v for key, v in point.items()}, **scores})
    return pd.DataFrame(rows).sort_values("f1", ascending=False, ignore_index=True)
