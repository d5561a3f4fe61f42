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


def test_a_one_pixel_first_grid_finds_the_same_circles_from_fewer_searches_and_leaves_large_ones_alone(monkeypatch):
    # Faint soft rims (probability 0.4, 1.5 px wide, over a floor of false rim) at sub-pixel centres, each
    # searched from a peak 0.2 r off: with rim_grid_px=1 the search lands on the drawn circle as the r/15 grid
    # does (within the floor's 0.15 px), from ~half its circles at 8-12 px; from 15 px it is the same search.
    import trn.detect.peaks as peaks

    circles = {None: 0, 1.0: 0}
    mean_rim_along = peaks._mean_rim_along

    def counted(rim, cx, cy, R, angles):
        if r < 15.0:
            circles[grid] += len(cx)
        return mean_rim_along(rim, cx, cy, R, angles)

    monkeypatch.setattr(peaks, "_mean_rim_along", counted)
    rng = np.random.default_rng(3)
    v, u = np.mgrid[0:128, 0:128]
    for r in (8.0, 9.5, 11.3, 17.0, 40.0):
        x0, y0 = 64.0 + rng.uniform(-1, 1, 2)
        rim = (0.4 * np.exp(-0.5 * ((np.hypot(u - x0, v - y0) - r) / 1.5) ** 2)).astype(np.float32)
        rim += rng.uniform(0.0, 0.05, rim.shape).astype(np.float32)
        found = {}
        for grid in (None, 1.0):
            found[grid] = peaks.circle_fit_on_rim(rim, x0 + 0.12 * r, y0 - 0.16 * r, 1.1 * r, grid_px=grid)
            np.testing.assert_allclose(found[grid][:3], [x0, y0, r], atol=0.15)
        if r > 15.0:
            assert found[1.0] == found[None]
    assert circles[1.0] < 0.6 * circles[None]  # 2,515 circles against 4,755 at 8, 9.5 and 11.3 px
    heat, logr = _heatmap([(60.0, 64.0, 30.0)])
    with pytest.raises(ValueError, match=r"rim_grid_px=3.0: expected a spacing in \(0, 2\] px"):
        extract_peaks(heat, logr, rim=heat, rim_refine_min_px=10.0, rim_refine="circle", rim_grid_px=3.0)
    with pytest.raises(ValueError, match="rim_grid_px=1.0: applies to rim_refine=circle only"):
        extract_peaks(heat, logr, rim=heat, rim_refine_min_px=10.0, rim_grid_px=1.0)


def test_the_rim_mean_along_circles_inside_and_cut_by_the_frame_matches_its_definition():
    # the fast path (every circle inside the image) and the masked one (some cut by the edge) against the
    # definition: the mean of the bilinear samples inside the image, -1 with less than half of them inside
    from trn.detect.peaks import _mean_rim_along

    rng = np.random.default_rng(4)
    rim = rng.random((64, 80)).astype(np.float32)
    angles = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)

    def definition(cx, cy, R):
        out = []
        for x0, y0, r0 in zip(cx, cy, R, strict=True):
            xs, ys = x0 + r0 * np.cos(angles), y0 + r0 * np.sin(angles)
            inside = (xs >= 0) & (xs <= 79) & (ys >= 0) & (ys <= 63)
            x, y = xs[inside], ys[inside]
            i, j = np.floor(x).astype(int), np.floor(y).astype(int)
            i1, j1 = np.minimum(i + 1, 79), np.minimum(j + 1, 63)
            fx, fy = x - i, y - j
            v = (rim[j, i] * (1 - fx) * (1 - fy) + rim[j, i1] * fx * (1 - fy) + rim[j1, i] * (1 - fx) * fy
                 + rim[j1, i1] * fx * fy)  # fmt: skip
            out.append(v.mean() if inside.mean() >= 0.5 else -1.0)
        return np.array(out)

    inside = (np.array([40.0, 30.3]), np.array([30.0, 31.7]), np.array([20.0, 12.5]))
    cut = (np.array([5.0, 78.0, 40.0]), np.array([30.0, 2.0, 30.0]), np.array([10.0, 12.0, 20.0]))
    for cx, cy, R in (inside, cut):
        np.testing.assert_allclose(_mean_rim_along(rim, cx, cy, R, angles), definition(cx, cy, R), atol=2e-3)
    assert _mean_rim_along(rim, *cut, angles)[1] == -1.0  # a quarter of that circle is in the frame


def test_a_higher_centre_threshold_keeps_the_peaks_a_lower_one_found_above_it():
    # what eval_detector's threshold sweep rests on: peaks at t are the peaks at a lower threshold scoring >= t
    rng = np.random.default_rng(2)
    heat, logr = np.zeros((128, 128), np.float32), np.zeros((128, 128), np.float32)
    for x, y, r, amplitude in zip(*rng.uniform([10, 10, 3, 0.35], [118, 118, 25, 1.0], (40, 4)).T, strict=True):
        h, lr = _heatmap([(x, y, r)])  # uneven peaks, some close together
        better = amplitude * h > heat
        heat[better], logr[better] = amplitude * h[better], lr[better]
    rim = rng.random(heat.shape).astype(np.float32)
    ext = {"rim": rim, "rim_refine_min_px": 8.0, "rim_refine": "circle", "rim_blend_px": 12.0}
    low = extract_peaks(heat, logr, center_threshold=0.3, **ext)
    for t in (0.5, 0.7, 0.9):
        at = extract_peaks(heat, logr, center_threshold=t, **ext)
        assert 0 < len(at) < len(low)
        pd.testing.assert_frame_equal(at.reset_index(drop=True), low[low["score"] >= t].reset_index(drop=True))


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
    half_turn = next(model.probabilities([im], tta="rot180"))
    np.testing.assert_allclose(half_turn, (maps[0] + maps[3][:, ::-1, ::-1]) / 2, atol=1e-5)
    mirror = next(model.probabilities([im], tta="hflip"))
    np.testing.assert_allclose(mirror, (maps[0] + maps[1][:, :, ::-1]) / 2, atol=1e-5)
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


class _AlwaysMirror:
    """An rng stand-in for centernet_sample: every mirror drawn."""

    def uniform(self):
        return 0.0


def test_offset_targets_point_every_peak_pixel_at_its_craters_centre_even_mirrored():
    from trn.detect.scenes import centernet_sample, scene_targets

    craters = pd.DataFrame({"x": [20.3, 41.8], "y": [30.6, 22.2], "r": [6.0, 12.0], "relief": [1.0, 1.0]})
    t = scene_targets(craters, (48, 64))
    yy, xx = np.nonzero(t["heat"] > 0.05)
    votes = np.stack([xx + t["dx"][yy, xx], yy + t["dy"][yy, xx]], 1)
    centres = craters[["x", "y"]].to_numpy()
    # every supported pixel votes for exactly one of the two centres, the nearer (by its Gaussian)
    gap = np.min(np.linalg.norm(votes[:, None] - centres[None], axis=2), axis=1)
    np.testing.assert_allclose(gap, 0.0, atol=1e-4)
    assert t["dx"][t["heat"] == 0].max() == 0.0
    image = np.zeros((48, 64), np.float32)
    mask = centernet_sample(image, t, _AlwaysMirror())["mask"].numpy()  # both mirrors
    assert mask.shape == (6, 48, 64)
    yy, xx = np.nonzero(mask[1] > 0.05)
    votes = np.stack([xx + mask[4][yy, xx], yy + mask[5][yy, xx]], 1)
    mirrored = np.stack([63 - centres[:, 0], 47 - centres[:, 1]], 1)
    gap = np.min(np.linalg.norm(votes[:, None] - mirrored[None], axis=2), axis=1)
    np.testing.assert_allclose(gap, 0.0, atol=1e-4)


def test_the_offset_vote_recovers_a_centre_the_broad_peak_misplaces():
    heat, logr = _heatmap([(40.3, 50.7, 25.0), (90.0, 90.0, 6.0)])
    true = {(40, 51): (42.1, 49.2), (90, 90): (90.4, 89.8)}  # the peaks sit off the craters' true centres
    v, u = np.mgrid[0:128, 0:128].astype(np.float32)
    offset = np.zeros((2, 128, 128), np.float32)
    near_first = np.hypot(u - 40.3, v - 50.7) < np.hypot(u - 90.0, v - 90.0)
    for (px, _py), (cx, cy) in true.items():
        sel = near_first if px == 40 else ~near_first
        offset[0][sel], offset[1][sel] = (cx - u)[sel], (cy - v)[sel]
    got = extract_peaks(heat, logr, center_threshold=0.3, offset=offset).sort_values("x").reset_index(drop=True)
    np.testing.assert_allclose(got[["x", "y"]].to_numpy(), [[42.1, 49.2], [90.4, 89.8]], atol=1e-4)
    peaks = extract_peaks(heat, logr, center_threshold=0.3, offset=offset, center_offset=False).sort_values("x")
    np.testing.assert_allclose(peaks[["x", "y"]].to_numpy(), [[40.3, 50.7], [90.0, 90.0]], atol=0.05)
    with pytest.raises(ValueError, match="center_offset=true: this detector has no centre-offset outputs"):
        extract_peaks(heat, logr, center_offset=True)


def test_test_time_augmentation_turns_the_offset_back_with_each_mirror_and_transpose():
    """A stand-in net that is exactly equivariant (heat and offset toward the brightest pixel of what it sees):
    every TTA view, undone, must give the plain view's maps -- a sign or axis left unturned fails."""
    from trn.detect.model import CraterDetector

    model = CraterDetector(head="centernet", center_offset=True).eval()

    def maps_toward_brightest(batch):
        B, _, H, W = batch.shape
        v, u = torch.meshgrid(torch.arange(H, dtype=torch.float32), torch.arange(W, dtype=torch.float32),
                              indexing="ij")  # fmt: skip
        out = torch.zeros(B, 5, H, W)
        for i in range(B):
            k = int(batch[i, 0].argmax())
            y, x = divmod(k, W)
            out[i, 1] = torch.exp(-((u - x) ** 2 + (v - y) ** 2) / 50.0)
            out[i, 2] = float(np.log(5.0))
            out[i, 3], out[i, 4] = x + 0.3 - u, y - 0.2 - v  # a centre off the pixel grid
        return out

    model._maps = maps_toward_brightest
    im = np.zeros((64, 64), np.uint8)
    im[20, 37] = 255
    plain = next(model.probabilities([im], tta="none"))
    for tta in ("rot180", "flips", "dihedral"):
        np.testing.assert_allclose(next(model.probabilities([im], tta=tta))[3:], plain[3:], atol=0.31)
    # the mirrored views' grid offsets (+0.3, -0.2) average out; each view's vote is still exact. A half
    # turn alone cancels both axes' offsets (the navigation camera's 2x TTA, detector=cnn_moon)
    for tta in ("rot180", "dihedral"):
        got = model.detect([im], tta=tta, center_threshold=0.5)[0]
        assert len(got) == 1 and abs(got["x"].iloc[0] - 37.0) < 1e-4 and abs(got["y"].iloc[0] - 20.0) < 1e-4
    one = model.detect([im], tta="none", center_threshold=0.5)[0]
    np.testing.assert_allclose(one[["x", "y"]].to_numpy(), [[37.3, 19.8]], atol=1e-4)


def test_a_fine_tune_grows_the_offset_outputs_from_zero_and_keeps_the_rest():
    from trn.detect.model import CraterDetector, centernet_loss

    torch.manual_seed(0)
    old = CraterDetector(head="centernet").eval()
    new = CraterDetector(head="centernet", center_offset=True)
    new.load_weights_from(old)
    new.eval()
    x = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        a, b = old(x), new(x)
    assert b.shape[1] == 5
    torch.testing.assert_close(b[:, :3], a, atol=1e-5, rtol=1e-5)
    assert b[:, 3:].abs().max() == 0
    with pytest.raises(ValueError, match="needs targets with dx, dy"):
        centernet_loss(b, torch.zeros(1, 4, 64, 64))
    with pytest.raises(ValueError, match="center_offset=true needs model.head=centernet"):
        CraterDetector(head="masks", center_offset=True)


def test_the_output_convolution_can_learn_faster_than_the_trunk():
    from trn.detect.model import CraterDetector

    model = CraterDetector(head="centernet", center_offset=True, lr=1e-3, cosine=False, head_lr_scale=10.0)
    opt = model.configure_optimizers()
    trunk, head = opt.param_groups
    assert (trunk["lr"], head["lr"]) == (1e-3, pytest.approx(1e-2))
    assert {id(p) for p in head["params"]} == {id(p) for p in model.net.segmentation_head.parameters()}
    assert sum(p.numel() for g in opt.param_groups for p in g["params"]) == sum(p.numel() for p in model.parameters())
    plain = CraterDetector(head="centernet", lr=1e-3, cosine=False).configure_optimizers()
    assert len(plain.param_groups) == 1  # as before the option: older runs' optimizer states still resume
