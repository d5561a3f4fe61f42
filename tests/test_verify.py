"""The candidate verifier (trn.detect.verify): its features on constructed maps, its labels, its fit, its file, and
its place in the detector (before the rim refinement, refusing a candidate threshold it was not fitted on)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import torch

from trn.detect.peaks import extract_peaks
from trn.detect.verify import (
    CLASSES,
    FEATURES,
    candidate_features,
    fit_verifier,
    load_verifier,
)


def _ring_map(size=96, centres=((40.0, 40.0, 12.0),), width=1.5):
    yy, xx = np.mgrid[:size, :size].astype(np.float32)
    rim = np.zeros((size, size), np.float32)
    for x, y, r in centres:
        rim = np.maximum(rim, np.exp(-0.5 * ((np.hypot(xx - x, yy - y) - r) / width) ** 2))
    return rim


def _peaks(size, centres, heights):
    yy, xx = np.mgrid[:size, :size].astype(np.float32)
    heat = np.zeros((size, size), np.float32)
    logr = np.zeros((size, size), np.float32)
    for (x, y, r), h in zip(centres, heights, strict=True):
        g = h * np.exp(-0.5 * ((xx - x) ** 2 + (yy - y) ** 2) / (r / 5.0) ** 2)
        logr = np.where(g > heat, np.log(r), logr)
        heat = np.maximum(heat, g)
    return heat, logr


def test_a_ringed_candidate_reads_its_ring_and_a_bare_one_does_not():
    rim = _ring_map()
    heat, logr = _peaks(96, [(40.0, 40.0, 12.0), (75.0, 75.0, 12.0)], [0.3, 0.3])
    det = pd.DataFrame({"x": [40.0, 75.0], "y": [40.0, 75.0], "a": [12.0, 12.0], "b": [12.0, 12.0],
                        "theta_deg": 0.0, "score": [0.3, 0.3]})  # fmt: skip
    f = pd.DataFrame(candidate_features(det, heat, logr, rim), columns=FEATURES)
    assert f.shape == (2, len(FEATURES))
    assert f.loc[0, "ring_1.0"] > 0.9 and f.loc[0, "ring_0.5"] < 0.01 and f.loc[0, "ring_1.6"] < 0.01
    assert f.loc[0, "cover_0.4"] == 1.0 and f.loc[0, "weakest_arc"] > 0.9
    assert f.loc[1, "ring_1.0"] < 0.01 and f.loc[1, "cover_0.2"] == 0.0
    np.testing.assert_allclose(f["log_heat"], np.log(0.3), rtol=1e-6)
    np.testing.assert_allclose(f["log_radius"], np.log(12.0), rtol=1e-6)
    np.testing.assert_allclose(f.loc[0, "edge_radii"], 40.0 / 12.0, rtol=1e-6)
    assert candidate_features(det.iloc[:0], heat, logr, rim).shape == (0, len(FEATURES))


def test_candidates_are_labelled_by_their_match_and_the_crater_size():
    from trn.tasks.fit_verifier import candidate_classes

    truth = pd.DataFrame({"x": [10.0, 50.0], "y": [10.0, 50.0], "a": [3.0, 8.0]})
    det = pd.DataFrame({"x": [10.5, 51.0, 80.0, 50.0], "y": [10.0, 50.5, 80.0, 53.5], "a": 5.0})
    # the 4th is 3.5 px from the big crater: beyond tau (and the 2nd is nearer anyway)
    np.testing.assert_array_equal(candidate_classes(det, truth, 2.0, 10.0), [1, 2, 0, 0])
    np.testing.assert_array_equal(candidate_classes(det, truth.iloc[:0], 2.0, 10.0), [0, 0, 0, 0])


def _separable(n=900, seed=0):
    """Features where the 'useful' class has a strong ring, 'false' none and 'small' a small radius."""
    rng = np.random.default_rng(seed)
    y = rng.integers(0, 3, n)
    X = rng.normal(0.0, 0.05, (n, len(FEATURES))).astype(np.float32)
    ring = FEATURES.index("ring_1.0")
    X[:, ring] += np.where(y == 2, 0.6, np.where(y == 1, 0.3, 0.0))
    X[:, FEATURES.index("log_radius")] += np.where(y == 1, 1.0, 2.5)
    return X, y


def test_a_fitted_verifier_keeps_craters_drops_the_rest_and_round_trips(tmp_path):
    X, y = _separable()
    model, losses = fit_verifier(X, y, epochs=30, seed=1, candidate_threshold=0.15, min_diameter_px=8.0)
    assert losses[-1] < 0.5 * losses[0]
    p = model.probabilities(X)
    kept = p[:, 2] >= 0.5 * p[:, 0]
    assert kept[y == 2].mean() > 0.95 and kept[y == 0].mean() < 0.05
    path = model.save(tmp_path / "v.pt")
    again = load_verifier(path)
    np.testing.assert_allclose(again.probabilities(X), p, atol=1e-6)
    assert (again.candidate_threshold, again.min_diameter_px) == (0.15, 8.0)
    with pytest.raises(ValueError, match=r"no candidate of class\(es\) \['small'\]"):
        fit_verifier(X[y != 1], y[y != 1], epochs=1)
    with pytest.raises(ValueError, match="do not pair"):
        fit_verifier(X[:, :3], y, epochs=1)


def test_a_wrong_or_missing_verifier_file_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="detector.verifier.path=.*nope.pt.*fit_verifier"):
        load_verifier(tmp_path / "nope.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="junk.pt: not a candidate verifier"):
        load_verifier(junk)
    other = tmp_path / "other.pt"
    torch.save({"kind": "something else"}, other)
    with pytest.raises(ValueError, match="other.pt: not a candidate verifier"):
        load_verifier(other)
    X, y = _separable(90)
    path = fit_verifier(X, y, epochs=1)[0].save(tmp_path / "old.pt")
    blob = torch.load(path, weights_only=True)
    blob["features"] = blob["features"][:-1]
    torch.save(blob, path)
    with pytest.raises(ValueError, match="old.pt: fitted on features.*refit it"):
        load_verifier(path)
    assert CLASSES == ("false", "small", "useful")


def test_extract_peaks_verifies_before_the_rim_refinement():
    rim = _ring_map(centres=((40.0, 40.0, 12.0), (75.0, 30.0, 12.0)))
    heat, logr = _peaks(96, [(41.0, 40.0, 12.0), (75.0, 30.0, 12.0)], [0.8, 0.5])
    seen = []

    def only_the_strongest(det, h, lr, r):
        seen.append(len(det))
        assert h is heat and lr is logr and r is rim
        return det["score"].to_numpy() > 0.6

    out = extract_peaks(heat, logr, rim=rim, rim_refine="circle", rim_refine_min_px=8.0, verify=only_the_strongest)
    assert seen == [2] and len(out) == 1
    assert abs(out["x"].iloc[0] - 40.0) < 0.3  # refined onto its ring after the verdict
    assert len(extract_peaks(heat, logr, rim=rim, verify=lambda d, *_: np.zeros(len(d), bool))) == 0


def test_the_detector_loads_its_verifier_and_refuses_a_lower_candidate_threshold(tmp_path):
    from trn.detect.detectors import CnnDetector
    from trn.detect.model import CraterDetector, export_detector

    torch.manual_seed(0)
    ckpt = export_detector(CraterDetector(head="centernet"), tmp_path / "c.ckpt")
    X, y = _separable(90)
    path = fit_verifier(X, y, epochs=1, candidate_threshold=0.2)[0].save(tmp_path / "v.pt")
    im = np.random.default_rng(0).integers(0, 255, (64, 64), dtype=np.uint8)
    low = CnnDetector(ckpt, center_threshold=0.1, verifier={"path": str(path), "min_ratio": 0.5})
    with pytest.raises(ValueError, match=r"center_threshold=0.1: below the candidate threshold 0.2 .*v.pt"):
        low.detect([im])
    with pytest.raises(ValueError, match="detector.verifier: expected keys path and min_ratio"):
        CnnDetector(ckpt, verifier={"min_ratio": 0.5})
    path = fit_verifier(X, y, epochs=1, candidate_threshold=0.0)[0].save(tmp_path / "v0.pt")
    plain = CnnDetector(ckpt, center_threshold=0.0, extraction={"min_radius_px": 0.0}).detect([im])[0]
    strict = CnnDetector(ckpt, center_threshold=0.0, extraction={"min_radius_px": 0.0},
                         verifier={"path": str(path), "min_ratio": 1e9}).detect([im])[0]  # fmt: skip
    lax = CnnDetector(ckpt, center_threshold=0.0, extraction={"min_radius_px": 0.0},
                      verifier={"path": str(path), "min_ratio": 0.0}).detect([im])[0]  # fmt: skip
    assert len(plain) > 0 and len(strict) == 0
    pd.testing.assert_frame_equal(lax, plain)


def test_the_verifiers_bytes_key_the_detections_caches(tmp_path):
    """Detections cached with one verifier file are not reused with another saved at the same path; a detector
    with none keys as before (only its checkpoint), and a pyramid keys the files of the detector it wraps."""
    from trn.sim.setup import detector_files_key

    ckpt, verifier = tmp_path / "c.ckpt", tmp_path / "v.pt"
    ckpt.write_bytes(b"weights")
    plain = {"checkpoint": str(ckpt)}
    assert set(detector_files_key(plain)) == {"checkpoint_sha256"}
    X, y = _separable(90)
    fit_verifier(X, y, epochs=1, seed=0)[0].save(verifier)
    with_v = {**plain, "verifier": {"path": str(verifier), "min_ratio": 0.7}}
    first = detector_files_key(with_v)
    fit_verifier(X, y, epochs=2, seed=1)[0].save(verifier)
    assert detector_files_key(with_v)["verifier_sha256"] != first["verifier_sha256"]
    assert detector_files_key(with_v)["checkpoint_sha256"] == first["checkpoint_sha256"]
    assert detector_files_key({"zoom": 2.0, "detector": with_v}) == detector_files_key(with_v)
    assert detector_files_key({"_target_": "trn.detect.detectors.HoughDetector"}) == {}
