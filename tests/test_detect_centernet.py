"""The centernet head: peak extraction on constructed heatmaps, the detector's extraction checks, and a brief
training on a tiny scene bank, end to end through the CLI."""

import numpy as np
import pandas as pd
import pytest
import torch

from tests.conftest import run_trn
from trn.detect.peaks import extract_peaks


def _heatmap(centres, shape=(128, 128)):
    heat = np.zeros(shape, np.float32)
    logr = np.zeros(shape, np.float32)
    v, u = np.mgrid[0 : shape[0], 0 : shape[1]]
    for x, y, r in centres:
        s = max(1.0, r / 5)
        g = np.exp(-((u - x) ** 2 + (v - y) ** 2) / (2 * s * s)).astype(np.float32)
        better = g > heat
        heat[better], logr[better] = g[better], np.log(r)
    return heat, logr


def _ring(x, y, a, b, shape=(128, 128), width=1.5):
    v, u = np.mgrid[0 : shape[0], 0 : shape[1]]
    rho = np.hypot((u - x) / a, (v - y) / b)
    return (np.abs(rho - 1.0) * np.sqrt(a * b) <= width).astype(np.float32)


def test_large_peaks_move_to_their_rim_fit_and_small_or_unsupported_ones_stay():
    # Two broad peaks 1.5 px off the centres of their rims; a third large peak has no rim; a small one is below
    # the refinement's size.
    heat, logr = _heatmap([(40.0, 40.0, 20.0), (95.5, 88.0, 16.0), (100.0, 25.0, 14.0), (20.0, 105.0, 5.0)])
    rim = np.maximum(_ring(41.5, 39.0, 20.0, 18.5), _ring(94.0, 89.0, 16.0, 16.0))
    rim = np.maximum(rim, _ring(21.0, 105.5, 5.0, 5.0))
    plain = extract_peaks(heat, logr, center_threshold=0.3).sort_values("x").reset_index(drop=True)
    refined = extract_peaks(heat, logr, center_threshold=0.3, rim=rim, rim_refine_min_px=8.0)
    refined = refined.sort_values("x").reset_index(drop=True)
    assert len(refined) == len(plain) == 4
    np.testing.assert_allclose(refined.loc[0, ["x", "y"]], plain.loc[0, ["x", "y"]])  # r 5: below the size
    np.testing.assert_allclose(refined.loc[1, ["x", "y"]].astype(float), [41.5, 39.0], atol=0.25)
    assert abs(refined.loc[1, "a"] - 20.0) < 0.6 and abs(refined.loc[1, "b"] - 18.5) < 0.6
    np.testing.assert_allclose(refined.loc[2, ["x", "y"]].astype(float), [94.0, 89.0], atol=0.25)
    np.testing.assert_allclose(refined.loc[3, ["x", "y"]], plain.loc[3, ["x", "y"]])  # no rim: the peak stands
    # a rim much larger than the peak's radius is another crater's: not taken
    far = extract_peaks(heat, logr, center_threshold=0.3, rim=_ring(40.0, 40.0, 32.0, 32.0), rim_refine_min_px=8.0)
    np.testing.assert_allclose(far.sort_values("x")["x"].to_numpy(), plain["x"].to_numpy())


def test_the_circle_search_centres_a_faint_broken_rim_the_thresholded_fit_cannot_see():
    # A large crater's rim as the real-image network draws it: faint (probability 0.3, under the ellipse fit's
    # 0.5 threshold) and cut away on its sunward third; the broad heat peak 3 px off. The circle search reads
    # the probabilities themselves and finds the centre; a rim twice the peak's size (another crater) is left.
    heat, logr = _heatmap([(60.0, 64.0, 30.0)])
    v, u = np.mgrid[0:128, 0:128]
    rim = (0.3 * np.exp(-0.5 * ((np.hypot(u - 63.0, v - 62.0) - 30.0) / 1.5) ** 2)).astype(np.float32)
    rim[(u - 63.0) > 12.0] = 0.0
    plain = extract_peaks(heat, logr, center_threshold=0.3)
    ellipse = extract_peaks(heat, logr, center_threshold=0.3, rim=rim, rim_refine_min_px=10.0)
    circle = extract_peaks(heat, logr, center_threshold=0.3, rim=rim, rim_refine_min_px=10.0, rim_refine="circle")
    assert len(plain) == len(ellipse) == len(circle) == 1
    np.testing.assert_allclose(ellipse[["x", "y"]].to_numpy(float), plain[["x", "y"]].to_numpy(float))
    np.testing.assert_allclose(circle[["x", "y"]].to_numpy(float)[0], [63.0, 62.0], atol=0.3)
    assert circle["a"].iloc[0] == plain["a"].iloc[0]  # the centre alone moves
    # blended at blend_px = the radius: halfway between the peak's centre and the circle's
    half = extract_peaks(heat, logr, center_threshold=0.3, rim=rim, rim_refine_min_px=10.0, rim_refine="circle",
                         rim_blend_px=30.0)  # fmt: skip
    np.testing.assert_allclose(half[["x", "y"]].to_numpy(float)[0],
                               0.5 * (plain[["x", "y"]].to_numpy(float)[0] + circle[["x", "y"]].to_numpy(float)[0]),
                               atol=1e-6)  # fmt: skip
    other = extract_peaks(heat, logr, center_threshold=0.3, rim=0.3 * _ring(60.0, 25.0, 60.0, 60.0, width=1.5),
                          rim_refine_min_px=10.0, rim_refine="circle")  # fmt: skip
    np.testing.assert_allclose(other[["x", "y"]].to_numpy(float), plain[["x", "y"]].to_numpy(float))
    small = extract_peaks(heat, logr, center_threshold=0.3, rim=rim, rim_refine_min_px=40.0, rim_refine="circle")
    np.testing.assert_allclose(small[["x", "y"]].to_numpy(float), plain[["x", "y"]].to_numpy(float))
    with pytest.raises(ValueError, match="rim_refine='hough'"):
        extract_peaks(heat, logr, rim=rim, rim_refine_min_px=10.0, rim_refine="hough")
    with pytest.raises(ValueError, match="rim_blend_px=12.0: applies to rim_refine=circle only"):
        extract_peaks(heat, logr, rim=rim, rim_refine_min_px=10.0, rim_blend_px=12.0)


def test_peaks_give_sub_pixel_centres_and_radii():
    centres = [(30.3, 40.7, 6.0), (90.6, 30.2, 15.0), (64.1, 100.45, 4.0)]
    det = extract_peaks(*_heatmap(centres), center_threshold=0.3).sort_values("x").reset_index(drop=True)
    assert len(det) == 3
    truth = pd.DataFrame(centres, columns=["x", "y", "r"]).sort_values("x").reset_index(drop=True)
    assert np.abs(det["x"] - truth["x"]).max() < 0.05
    assert np.abs(det["y"] - truth["y"]).max() < 0.05
    assert np.allclose(det["a"], truth["r"], rtol=1e-5)


def test_size_aware_suppression_keeps_a_small_crater_on_a_large_ones_rim():
    heat, logr = _heatmap([(60.0, 60.0, 30.0)])
    h2, l2 = _heatmap([(60.0, 35.0, 4.0)])
    take = h2 > heat
    heat[take], logr[take] = h2[take], l2[take]
    det = extract_peaks(heat, logr, center_threshold=0.3)
    assert len(det) == 2
    # a duplicate peak of the same crater 2 px away is suppressed
    dup, dl = _heatmap([(60.0, 60.0, 30.0)])
    d2, _ = _heatmap([(62.0, 60.0, 30.0)])
    assert len(extract_peaks(np.maximum(dup, 0.99 * d2), dl, center_threshold=0.3)) == 1


def test_border_rule_and_threshold():
    heat, logr = _heatmap([(3.0, 60.0, 8.0), (60.0, 60.0, 8.0)])
    assert len(extract_peaks(heat, logr, drop_border=True)) == 1
    assert len(extract_peaks(heat, logr, drop_border=False)) == 2
    assert len(extract_peaks(heat * 0.2, logr, center_threshold=0.3)) == 0


def test_cnn_detector_checks_extraction_keys_against_the_head(tmp_path):
    from trn.detect.detectors import CnnDetector
    from trn.detect.model import CraterDetector, export_detector

    with pytest.raises(ValueError, match=r"unknown key\(s\) \['no_such'\]"):
        CnnDetector(tmp_path / "x.ckpt", extraction={"no_such": 1})
    ckpt = export_detector(CraterDetector(head="centernet"), tmp_path / "c.ckpt")
    masks_only = CnnDetector(ckpt, extraction={"min_center_px": 4})
    with pytest.raises(ValueError, match="do not apply.*head 'centernet'"):
        masks_only.detect([np.zeros((64, 64), np.uint8)])
    ok = CnnDetector(ckpt, center_threshold=0.99, extraction={"nms_radius_frac": 0.5})
    out = ok.detect([np.zeros((64, 64), np.uint8)])
    assert list(out[0].columns) == ["x", "y", "a", "b", "theta_deg", "score"]


def test_centernet_loss_is_lower_for_the_right_answer():
    from trn.detect.model import centernet_loss

    heat, logr = _heatmap([(20.0, 20.0, 5.0), (40.0, 44.0, 8.0)], (64, 64))
    rim = np.zeros_like(heat)
    target = torch.from_numpy(np.stack([rim, heat, logr, np.ones_like(heat)]))[None]
    p = torch.from_numpy(heat).clamp(1e-4, 1 - 1e-4)
    good = torch.stack([torch.full_like(p, -8.0), torch.log(p / (1 - p)), torch.from_numpy(logr)])[None]
    bad = good.clone()
    bad[:, 1] = 0.0  # heat 0.5 everywhere
    worse_r = good.clone()
    worse_r[:, 2] += 0.5
    assert centernet_loss(good, target) < centernet_loss(bad, target)
    assert centernet_loss(good, target) < centernet_loss(worse_r, target)


@pytest.mark.slow  # 23 s: a training run; `make test-full`
def test_brief_training_on_a_tiny_scene_bank(outdir, tmp_path):
    """+experiment=train_detector_real, 2 steps on a 6-scene bank built on the fly, selected on val_loss;
    the exported checkpoint loads as a centernet detector."""
    res = run_trn("+experiment=train_detector_real", "logger=none", "task.scene_bank.n=6", "task.scene_bank.workers=1",
                  "task.select_on_images=null", "task.batch_size=2", "task.num_workers=0", "task.val_fraction=0.34",
                  "trainer.max_epochs=1", "+trainer.limit_train_batches=2", output_dir=outdir, timeout=500)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    banks = list((outdir / "cache" / "scenes").glob("bank-*"))
    assert len(banks) == 1 and (banks[0] / ".complete").is_file()
    assert len(list(banks[0].glob("*.parquet"))) == 6
    ckpt = next(outdir.glob("runs/*/*/detector.ckpt"))
    from trn.detect.model import load_detector

    model = load_detector(ckpt)
    assert model.head == "centernet"
    maps = next(model.probabilities([np.zeros((64, 64), np.uint8)]))
    assert maps.shape == (3, 64, 64)


def test_test_time_augmentation_is_the_mean_of_the_unmirrored_views(tmp_path):
    from trn.detect.detectors import CnnDetector
    from trn.detect.model import CraterDetector, export_detector

    torch.manual_seed(0)
    model = CraterDetector(head="centernet").eval()
    rng = np.random.default_rng(1)
    im = rng.integers(0, 255, (64, 96), dtype=np.uint8)  # not square: a wrong un-transpose fails loudly
    views = [im, im[:, ::-1], im[::-1], im[::-1, ::-1]]
    maps = list(model.probabilities([np.ascontiguousarray(v) for v in views], tta="none"))
    expected = (maps[0] + maps[1][:, :, ::-1] + maps[2][:, ::-1] + maps[3][:, ::-1, ::-1]) / 4
    got = next(model.probabilities([im], tta="flips"))
    np.testing.assert_allclose(got, expected, atol=1e-5)
    square = rng.integers(0, 255, (64, 64), dtype=np.uint8)
    eight = next(model.probabilities([square], tta="dihedral"))
    transposed = [np.ascontiguousarray(v.T) for v in (square, square[:, ::-1], square[::-1], square[::-1, ::-1])]
    tmaps = [m.transpose(0, 2, 1) for m in model.probabilities(transposed, tta="none")]
    four = next(model.probabilities([square], tta="flips"))
    # transposed back, tmaps[k] is the map of the k-th mirror image: un-mirrored as above
    t_mean = (tmaps[0] + tmaps[1][:, :, ::-1] + tmaps[2][:, ::-1] + tmaps[3][:, ::-1, ::-1]) / 4
    np.testing.assert_allclose(eight, (four + t_mean) / 2, atol=1e-5)
    with pytest.raises(ValueError, match="detector.tta='rot'"):
        next(model.probabilities([im], tta="rot"))
    ckpt = export_detector(model, tmp_path / "c.ckpt")
    plain = CnnDetector(ckpt, center_threshold=0.0, extraction={"min_radius_px": 0.0}).detect([square])[0]
    scaled = CnnDetector(ckpt, center_threshold=0.0, radius_scale=1.3, extraction={"min_radius_px": 0.0})
    np.testing.assert_allclose(scaled.detect([square])[0]["a"], 1.3 * plain["a"], rtol=1e-6)
    with pytest.raises(ValueError, match="detector.radius_scale"):
        CnnDetector(ckpt, radius_scale=0.0)
