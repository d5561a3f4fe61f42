"""The misses' anatomy (trn.eval.anatomy) on constructed frames: a nested crater, an off-centre find and an unseen
crater are told apart, and its recall is the scorer's recall over every catalog crater in the frame."""

import numpy as np
import pandas as pd
import pytest

from trn.eval.anatomy import anatomy_bins, anatomy_metrics, crater_anatomy
from trn.eval.metrics import crater_table, metrics_from_table


def _truth(rows):
    return pd.DataFrame(rows, columns=["frame", "x", "y", "a", "relief"]).assign(b=lambda t: t["a"])


def test_nested_off_centre_and_unseen_misses_are_told_apart():
    truth = _truth([
        (1, 128.0, 128.0, 30.0, 0.9),   # a large crater, found
        (1, 140.0, 128.0, 6.0, 0.8),    # on its floor: nested, no detection near -- unseen
        (1, 40.0, 40.0, 8.0, 0.4),      # found 3 px off (inside half its radius): off-centre
        (1, 2.0, 100.0, 10.0, 0.9),     # rim cut by the frame's edge: not counted
        (1, 200.0, 200.0, 3.0, 0.9),    # under 10 px across: not counted
    ])  # fmt: skip
    det = {1: pd.DataFrame({"x": [128.3, 43.0], "y": [127.8, 40.0], "a": [29.0, 8.0]})}
    table = crater_anatomy(det, truth, tau_px=2.0, size=(256, 256), min_diameter_px=10.0)
    assert table["radius_px"].tolist() == [30.0, 6.0, 8.0]
    assert table["hit"].tolist() == [True, False, False]
    assert table["nested"].tolist() == [False, True, False]
    assert table["off_centre"].tolist() == [False, False, True]
    assert table["nearest_radii"].iloc[2] == pytest.approx(3.0 / 8.0)
    m = anatomy_metrics(table)
    assert m["craters"] == 3 and m["misses"] == 2
    assert m["recall_nested"] == 0.0 and m["recall_not_nested"] == 0.5
    assert m["misses_nested_fraction"] == 0.5
    assert m["misses_off_centre_fraction"] == 0.5 and m["misses_unseen_fraction"] == 0.5
    # a detection another crater took does not make a miss off-centre: the large crater's own detection lies
    # within half the radius of a crater of radius 25 beside it, which stays unseen
    beside = _truth([(1, 128.0, 128.0, 30.0, 0.9), (1, 135.0, 128.0, 25.0, 0.9)])
    t2 = crater_anatomy({1: det[1].iloc[:1]}, beside, 2.0, (256, 256), 10.0)
    assert t2["hit"].tolist() == [True, False] and not t2["off_centre"].any()
    assert np.isinf(t2["nearest_radii"].iloc[1])


def test_its_recall_is_the_scorers_over_every_catalog_crater_in_the_frame_and_the_bins_add_up():
    rng = np.random.default_rng(3)
    rows, det = [], {}
    for f in range(20):
        n = 30
        x, y, a = rng.uniform(0, 256, n), rng.uniform(0, 256, n), rng.uniform(2, 40, n)
        rows += [(f, *v) for v in zip(x, y, a, rng.uniform(0, 1, n), strict=True)]
        seen = rng.random(n) < 0.7
        jitter = rng.normal(0, 1.5, (seen.sum(), 2))
        det[f] = pd.DataFrame({"x": x[seen] + jitter[:, 0], "y": y[seen] + jitter[:, 1], "a": a[seen]})
    truth = _truth(rows)
    table = crater_anatomy(det, truth, 2.0, (256, 256), 10.0)
    scores, counts = crater_table(det, truth, 2.0, (256, 256), 10.0)
    framed, _ = metrics_from_table(scores, counts, 10.0, in_frame=True)
    assert len(table) == framed["truth"]
    assert table["hit"].mean() == pytest.approx(framed["recall"])
    bins = anatomy_bins(table)
    by = bins.index.get_level_values("by")
    assert bins["craters"][by == "radius_px"].sum() == len(table)
    assert bins["craters"][by == "relief"].sum() == len(table)
    assert (bins["recall"].dropna().between(0, 1)).all()


def test_no_detections_anywhere_leaves_every_crater_unseen():
    truth = _truth([(0, 100.0, 100.0, 12.0, 0.5), (0, 60.0, 60.0, 7.0, 0.5)])
    table = crater_anatomy({}, truth, 2.0, (256, 256), 10.0)
    m = anatomy_metrics(table)
    assert m["recall_not_nested"] == 0.0 and m["misses_unseen_fraction"] == 1.0
    assert np.isnan(m["recall_nested"])  # no nested crater to score
