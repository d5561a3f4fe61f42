"""Degradation-aware labels and scores: a crater's surviving relief measured on the DEM, faint craters
kept in the table but not drawn, the scored-crater rules, and the rim-only ring detections."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd
import pytest

from trn.data.catalog import CraterIndex
from trn.data.labels import CENTER, RIM, crater_labels, crater_relief
from trn.detect.extract import extract_craters, refine_ring
from trn.eval.extraction_grid import grid_points, sweep
from trn.eval.metrics import crater_table, metrics_from_table, score_images, scored
from trn.geo.cameras import OrthoCamera, nadir_pose
from trn.geo.frames import latlonalt_to_xyz
from trn.world.morphology import profile

CAMERA = OrthoCamera()  # 256 px over 100 km: 390.625 m/px
POSE = nadir_pose(latlonalt_to_xyz(0.0, 0.0, 100e3))
GSD_KM = 100.0 / 256


def dem_with(craters: pd.DataFrame, degradation: dict[int, float], tilt_m_per_px: float = 0.0) -> np.ndarray:
    """Heights (m) under the camera: each labelled crater's published profile at its degradation."""
    v, u = np.mgrid[0:256, 0:256].astype(float)
    z = tilt_m_per_px * u
    for k, r in enumerate(craters.itertuples()):
        x = np.hypot(u - r.x, v - r.y) / r.a
        z += profile(x.ravel(), r.diameter_km, degradation.get(k, 0.0)).reshape(x.shape)
    return z


@pytest.fixture(scope="module")
def three_craters():
    cat = pd.DataFrame({"id": ["fresh", "worn", "gone"], "lat": [0.0, 0.6, -0.6], "lon": [-0.6, 0.5, 0.5],
                        "diameter_km": [12.0, 12.0, 12.0]})  # fmt: skip
    _, table = crater_labels(CraterIndex(cat), CAMERA, POSE, min_diameter_km=1.0)
    return cat, table.set_index("crater_id").loc[["fresh", "worn", "gone"]].reset_index()


def test_relief_is_one_for_a_fresh_crater_and_falls_with_degradation(three_craters):
    _, table = three_craters
    relief = crater_relief(dem_with(table, {1: 0.6, 2: 1.0}, tilt_m_per_px=30.0), table)
    assert 0.8 < relief[0] < 1.2  # fresh (a tilted plain cancels out)
    assert relief[2] < relief[1] < relief[0]
    flat = crater_relief(np.zeros((256, 256)), table)
    assert np.allclose(flat, 0.0)


def test_faint_craters_stay_in_the_table_but_are_not_drawn(three_craters):
    cat, table = three_craters
    dem = dem_with(table, {1: 0.5, 2: 1.0})
    erased = dem - dem_with(table.iloc[2:], {})  # the third crater's relief removed: a younger infill
    relief = crater_relief(erased, table)
    assert relief[2] < 0.05 < relief[0]
    target, labelled = crater_labels(CraterIndex(cat), CAMERA, POSE, min_diameter_km=1.0, dem=erased,
                                     min_relief=0.2)  # fmt: skip
    row = labelled.set_index("crater_id")
    assert list(row.loc[["fresh", "gone"], "labelled"]) == [True, False]
    for cid, drawn in [("fresh", True), ("gone", False)]:
        x, y = int(round(row.loc[cid, "x"])), int(round(row.loc[cid, "y"]))
        assert (target[y, x, CENTER] > 0) == drawn
        assert (target[y - 20 : y + 20, x - 20 : x + 20, RIM].max() > 0) == drawn
    _, unmeasured = crater_labels(CraterIndex(cat), CAMERA, POSE, min_diameter_km=1.0, min_relief=0.2)
    assert unmeasured["labelled"].all() and unmeasured["relief"].isna().all()  # no DEM: label everything


def test_scored_craters_follow_the_rules_and_unscored_hits_are_not_false_alarms():
    truth = pd.DataFrame({"frame": 0, "x": [50.0, 3.0, 150.0, 200.0], "y": [50.0, 100.0, 150.0, 60.0],
                          "a": [10.0, 8.0, 10.0, 2.0], "relief": [0.9, 0.9, 0.05, np.nan]})  # fmt: skip
    det = {0: truth[["x", "y"]].iloc[:3]}  # the visible, the cut-off and the faint one found; no false alarm
    table, counts = crater_table(det, truth, 2.0)
    assert list(table["in_frame"]) == [True, False, True, True]
    assert list(scored(table, 10.0, 0.2, True)) == [True, False, False, False]
    assert list(scored(table, 0.0, 0.2, False)) == [True, True, False, True]  # unknown relief counts
    m, _ = metrics_from_table(table, counts, 10.0, 0.2, True)
    assert m["truth"] == 1 and m["recall"] == 1.0 and m["precision"] == 1.0
    m_all, _ = score_images(det, truth, 2.0, 10.0)
    assert m_all["truth"] == 3 and m_all["recall"] == pytest.approx(1.0)


def test_sized_precision_counts_only_the_false_alarms_of_the_scored_sizes():
    truth = pd.DataFrame({"frame": 0, "x": [50.0, 150.0], "y": [50.0, 150.0], "a": [10.0, 2.0], "relief": 1.0})
    # both craters found; false alarms: two small (r 2 px) where nothing is, one large (r 8 px), and on a frame
    # with no catalog crater in view one small and one large
    det = {0: pd.DataFrame({"x": [50.0, 150.0, 100.0, 200.0, 30.0], "y": [50.0, 150.0, 100.0, 30.0, 200.0],
                            "a": [10.0, 2.0, 2.0, 2.0, 8.0]}),
           1: pd.DataFrame({"x": [10.0, 90.0], "y": [10.0, 90.0], "a": [2.0, 6.0]})}  # fmt: skip
    table, counts = crater_table(det, truth, 2.0, min_diameter_px=10.0)
    assert list(counts["false_alarms"]) == [3, 2] and list(counts["sized_false_alarms"]) == [1, 1]
    m, _ = metrics_from_table(table, counts, 10.0)
    assert m["truth"] == 1 and m["recall"] == 1.0
    assert m["precision"] == pytest.approx(1 / 6) and m["precision_sized"] == pytest.approx(1 / 3)
    unsized = {k: d[["x", "y"]] for k, d in det.items()}  # detections without a size: every one counts
    m_unsized, _ = metrics_from_table(*crater_table(unsized, truth, 2.0), 10.0)
    assert m_unsized["precision_sized"] == m_unsized["precision"] == pytest.approx(1 / 6)


def ring_map(rings, size=256, width=3):
    rim = np.zeros((size, size), np.uint8)
    for x, y, r in rings:
        cv2.circle(rim, (int(round(x * 16)), int(round(y * 16))), int(round(r * 16)), 255, width, cv2.LINE_AA, 4)
    return rim / 255.0


def test_a_large_ring_without_a_center_is_found_at_its_center():
    rim = ring_map([(120.3, 131.7, 45.0), (60.0, 60.0, 4.0)])
    center = np.zeros_like(rim)
    det = extract_craters(rim, center)
    assert len(det) == 1  # the big ring; the small one is below rim_only_min_px and has no center
    assert np.hypot(det.x[0] - 120.3, det.y[0] - 131.7) < 0.3 and abs(det.a[0] - 45.0) < 1.5
    assert extract_craters(rim, center, rim_only_min_px=None).empty


def test_crossing_rims_are_two_craters_and_their_lens_none():
    rim = ring_map([(100.0, 128.0, 30.0), (140.0, 128.0, 30.0)])
    det = extract_craters(rim, np.zeros_like(rim))
    truth = np.array([[100.0, 128.0], [140.0, 128.0]])
    err = np.hypot(*(det[["x", "y"]].to_numpy()[:, None] - truth[None]).transpose(2, 0, 1))
    assert len(det) == 2 and err.min(axis=0).max() < 0.5


def test_a_broken_ring_needs_enough_support():
    rim = ring_map([(128.0, 128.0, 40.0)])
    v, u = np.mgrid[0:256, 0:256]
    gap = np.abs(np.degrees(np.arctan2(v - 128.0, u - 128.0))) < 60  # a third of the rim not seen
    broken = np.where(gap, 0.0, rim)
    assert len(extract_craters(rim, np.zeros_like(rim))) == 1
    assert extract_craters(broken, np.zeros_like(broken)).empty  # 2/3 support < ring_support 0.75
    det = extract_craters(broken, np.zeros_like(broken), ring_support=0.6)
    assert len(det) == 1 and np.hypot(det.x[0] - 128, det.y[0] - 128) < 0.5


def test_the_ring_refinement_ignores_a_small_rim_touching_it():
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    ring = np.stack([128 + 40 * np.cos(t), 128 + 40 * np.sin(t)], axis=1)
    blob = np.stack([128 + 6 * np.cos(t[:100] * 4), 86 + 6 * np.sin(t[:100] * 4)], axis=1)  # a small rim on it
    pts = np.vstack([ring, blob])
    (cx, cy), (w, h), _ = cv2.fitEllipse(pts.astype(np.float32))
    assert np.hypot(cx - 128, cy - 128) > 0.5  # least squares is pulled
    (rx, ry), (rw, rh), _ = refine_ring(pts, ((129.0, 127.0), (80.0, 80.0), 0.0))  # from a start ~1.4 px off
    assert np.hypot(rx - 128, ry - 128) < 0.2 and abs(rw / 2 - 40) < 0.5


def test_a_center_cut_by_the_frame_edge_is_dropped():
    center = np.zeros((256, 256))
    cv2.circle(center, (1, 100), 2, 1.0, -1)
    cv2.circle(center, (100, 100), 2, 1.0, -1)
    rim = np.zeros_like(center)
    assert len(extract_craters(rim, center)) == 1
    assert len(extract_craters(rim, center, drop_border=False)) == 2


def test_the_extraction_sweep_ranks_the_rim_only_rule_first_where_centers_are_missing():
    rng = np.random.default_rng(0)
    truth, probs = [], []
    for f in range(3):
        rings = [(rng.uniform(60, 196), rng.uniform(60, 196), 40.0)]
        rim = ring_map(rings)
        truth += [{"frame": f, "x": x, "y": y, "a": r} for x, y, r in rings]
        probs.append(np.stack([rim, np.zeros_like(rim)]))
    assert grid_points({"a": [1, 2], "b": [None]}) == [{"a": 1, "b": None}, {"a": 2, "b": None}]
    table = sweep(probs, pd.DataFrame(truth), [0, 1, 2], {}, {"rim_only_min_px": [8.0, None]}, 2.0, 10.0, None,
                  True)  # fmt: skip
    assert table["rim_only_min_px"].iloc[0] == 8.0 and table["recall"].iloc[0] == 1.0
    assert table["recall"].iloc[1] == 0.0


def test_the_relief_dem_is_the_worlds_own_or_none_and_a_typo_is_named():
    from omegaconf import OmegaConf

    from trn.data.splits import terrain_heights

    class Mosaic:  # a plain GeoTIFF mosaic: no DEM of its own
        pass

    class WorldShaded:  # a layer of a world (WorldMap's signature): the relief comes from its dem layer
        def __init__(self, world, layer="shaded"):
            self.world, self.layer = world, layer

    cfg = lambda dem: OmegaConf.create({"data": {"dem": dem}})  # noqa: E731
    assert terrain_heights(cfg("auto"), Mosaic()) is None
    world = object()
    assert terrain_heights(cfg(None), WorldShaded(world)) is None
    dem = terrain_heights(cfg("auto"), WorldShaded(world))
    assert isinstance(dem, WorldShaded) and dem.world is world and dem.layer == "dem"
    sun = type("DemSun", (), {"dem": "the world's dem layer"})()
    assert terrain_heights(cfg("auto"), sun) == "the world's dem layer"
    with pytest.raises(ValueError, match=r"data.dem='lola'"):
        terrain_heights(cfg("lola"), Mosaic())
