"""The detector: ellipse extraction, metrics, a tiny training run and its checkpoint, safe loading."""

from __future__ import annotations

import pickle
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import pytorch_lightning as pl
import torch

from tests.maps_helpers import blob_image, write_global
from trn.data.catalog import CraterIndex
from trn.data.dataset_folder import write_dataset
from trn.data.labels import crater_labels
from trn.data.maps import GeoTiffMap
from trn.detect.datamodule import CraterDataModule
from trn.detect.datasets import to_tensors
from trn.detect.extract import extract_craters
from trn.detect.model import CraterDetector, export_detector, load_detector
from trn.detect.network import EncoderWeightsUnavailable, build_unetpp
from trn.eval.metrics import score_images
from trn.geo.cameras import OrthoCamera, nadir_pose
from trn.geo.frames import latlonalt_to_xyz

CAMERA = OrthoCamera()
POSE = nadir_pose(latlonalt_to_xyz(0.0, 0.0, 100e3))


def scene(n=30, seed=0) -> tuple[np.ndarray, pd.DataFrame, pd.DataFrame]:
    rng = np.random.default_rng(seed)
    cat = pd.DataFrame({"id": [str(i) for i in range(n)], "lat": rng.uniform(-1.5, 1.5, n),
                        "lon": rng.uniform(-1.5, 1.5, n), "diameter_km": rng.uniform(3, 15, n)})  # fmt: skip
    target, table = crater_labels(CraterIndex(cat), CAMERA, POSE, min_diameter_km=1.0)
    return target, table, cat


def test_extraction_recovers_labelled_craters_sub_pixel():
    target, table, _ = scene()
    det = extract_craters(target[..., 0] / 255.0, target[..., 1] / 255.0)
    metrics, _ = score_images({0: det}, table.assign(frame=0), tau_px=2.0, min_diameter_px=0.0)
    assert metrics["recall"] >= 0.9 and metrics["precision"] >= 0.9
    assert metrics["radial_mean_px"] < 0.1
    from scipy.spatial import cKDTree

    _, j = cKDTree(table[["x", "y"]].to_numpy()).query(det[["x", "y"]].to_numpy())
    err = np.abs(det["a"].to_numpy() - table["a"].to_numpy()[j])
    sized = np.isfinite(err)
    assert sized.mean() >= 0.6 and np.median(err[sized]) < 0.7


def test_metrics_recover_injected_noise_and_count_false_alarms():
    rng = np.random.default_rng(1)
    truth = pd.DataFrame({"frame": np.repeat(np.arange(50), 40), "x": rng.uniform(10, 240, 2000),
                          "y": rng.uniform(10, 240, 2000), "a": rng.uniform(6, 30, 2000)})  # fmt: skip
    perfect = {f: g[["x", "y"]] for f, g in truth.groupby("frame")}
    m, _ = score_images(perfect, truth)
    assert m["recall"] == 1.0 and m["precision"] == 1.0 and m["radial_mean_px"] == 0.0
    sigma = 0.4
    noisy = {f: g[["x", "y"]] + rng.normal(0, sigma, (len(g), 2)) for f, g in truth.groupby("frame")}
    m, _ = score_images(noisy, truth, tau_px=3.0)
    assert m["dx_std_px"] == pytest.approx(sigma, rel=0.08) and m["dy_std_px"] == pytest.approx(sigma, rel=0.08)
    assert m["radial_mean_px"] == pytest.approx(sigma * np.sqrt(np.pi / 2), rel=0.08)  # Rayleigh mean
    extra = {f: pd.concat([d, pd.DataFrame({"x": [1.0], "y": [1.0]})]) for f, d in perfect.items()}
    m, _ = score_images(extra, truth)
    assert m["false_alarms"] == 50 and m["precision"] == pytest.approx(2000 / 2050)
    assert m["false_alarms_off_centre"] == 0  # (1, 1) is inside no crater's half radius


def test_false_alarms_on_a_crater_off_centre_are_told_apart_from_the_rest():
    truth = pd.DataFrame({"frame": [0, 0], "x": [60.0, 180.0], "y": [60.0, 180.0], "a": [30.0, 4.0]})
    # the big crater found 5 px off (beyond the 2 px rule, inside half its radius), the small one 3 px off
    # (outside half its 4 px radius), one detection on empty ground
    det = {0: pd.DataFrame({"x": [65.0, 183.0, 120.0], "y": [60.0, 180.0, 20.0]})}
    m, _ = score_images(det, truth)
    assert m["false_alarms"] == 3 and m["false_alarms_off_centre"] == 1
    assert m["off_centre_fraction"] == pytest.approx(1 / 3)
    m, _ = score_images(det, truth, tau_px=6.0)  # a wide rule: the big crater is a hit, the small one too
    assert m["false_alarms"] == 1 and m["false_alarms_off_centre"] == 0


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory) -> Path:
    """Six rendered, labelled frames from a GeoTIFF the test writes (bumps at the crater places)."""
    root = tmp_path_factory.mktemp("detect")
    rng = np.random.default_rng(2)
    cat = pd.DataFrame({"id": [str(i) for i in range(40)], "lat": rng.uniform(-2, 2, 40),
                        "lon": rng.uniform(-2, 2, 40), "diameter_km": rng.uniform(6, 15, 40)})  # fmt: skip
    img = blob_image(3600, 1800, -180.0, list(zip(cat["lat"], cat["lon"], strict=True)), sigma_km=3.0)
    tif = write_global(root / "map.tif", img.astype(np.float32))
    places = [(0, 0), (0.5, 0.5), (-0.5, 0.3), (1, -1), (-1, 1), (0, 1)]
    frames = pd.DataFrame([{"frame": k, "t": 0.0, "lat": la, "lon": lo, "alt_km": 100.0}
                           for k, (la, lo) in enumerate(places)])  # fmt: skip
    xyz = latlonalt_to_xyz(np.radians(frames["lat"]), np.radians(frames["lon"]), 100e3)
    frames[["x", "y", "z"]] = xyz
    frames[["vx", "vy", "vz"]] = 0.0
    with GeoTiffMap(tif) as m:
        write_dataset(root / "ds", frames, m, CraterIndex(cat), CAMERA, {"min_diameter_km": 1.0}, {})
    return root / "ds"


def _train_briefly(model, data, limit_val_batches: int = 0):
    """25 steps on the tiny dataset; the loss on one fixed batch before and after, and the trainer."""
    data.setup()
    batch = next(iter(data.train_dataloader()))
    with torch.no_grad():
        before = float(model.loss(model(batch["image"]), batch["mask"]))
    trainer = pl.Trainer(max_steps=25, logger=False, enable_checkpointing=False, enable_progress_bar=False,
                         accelerator="cpu", num_sanity_val_steps=0, limit_val_batches=limit_val_batches)  # fmt: skip
    trainer.fit(model, data)
    model.eval()
    with torch.no_grad():
        after = float(model.loss(model(batch["image"]), batch["mask"]))
    return before, after, trainer


def test_tiny_training_lowers_the_loss_and_the_checkpoint_loads_back(tiny_dataset, tmp_path):
    pl.seed_everything(0)
    data = CraterDataModule(tiny_dataset, val_fraction=0.2, batch_size=4, crop=64)
    model = CraterDetector(lr=3e-3, cosine=False)
    before, after, _ = _train_briefly(model, data)
    assert after < 0.8 * before
    path = export_detector(model, tmp_path / "detector.ckpt")
    loaded = load_detector(path)
    image = np.zeros((256, 256), np.uint8)
    with torch.no_grad():
        np.testing.assert_allclose(
            loaded(torch.zeros(1, 3, 64, 64)).numpy(), model(torch.zeros(1, 3, 64, 64)).numpy(), atol=1e-5
        )
    (det,) = loaded.detect([image])
    assert list(det.columns) == ["x", "y", "a", "b", "theta_deg", "score"]


def test_bad_checkpoints_are_refused_by_name(tmp_path):
    with pytest.raises(FileNotFoundError, match="absent.ckpt"):
        load_detector(tmp_path / "absent.ckpt")
    (tmp_path / "garbage.ckpt").write_bytes(b"not a checkpoint at all")
    with pytest.raises(ValueError, match="garbage.ckpt: not a readable weights-only checkpoint"):
        load_detector(tmp_path / "garbage.ckpt")

    class Payload:  # a pickle that would run code when loaded without weights_only
        def __reduce__(self):
            return (print, ("pwned",))

    with open(tmp_path / "evil.ckpt", "wb") as fh:
        pickle.dump({"state_dict": Payload(), "hyper_parameters": {}}, fh)
    with pytest.raises(ValueError, match="evil.ckpt: not a readable weights-only checkpoint"):
        load_detector(tmp_path / "evil.ckpt")
    other = CraterDetector(encoder="tu-mobilenetv3_small_100", decoder_channels=(32, 16, 8, 8, 8))
    ckpt = {
        "state_dict": other.state_dict(),
        "hyper_parameters": {**dict(other.hparams), "decoder_channels": [64, 32, 16, 8, 8]},
    }
    torch.save(ckpt, tmp_path / "wrong.ckpt")
    with pytest.raises(ValueError, match="wrong.ckpt: weights do not fit"):
        load_detector(tmp_path / "wrong.ckpt")


def test_imagenet_weights_offline_fail_fast_and_say_why():
    start = time.perf_counter()
    try:
        build_unetpp("resnet18", (16, 16, 16, 16, 16), "imagenet")
    except EncoderWeightsUnavailable as exc:
        assert "model.encoder_weights='imagenet'" in str(exc) and "encoder_weights=null" in str(exc)
    else:
        pytest.skip("ImageNet weights for resnet18 are in the local cache here")
    assert time.perf_counter() - start < 60


def test_simulated_detector_is_exact_without_noise_and_recovers_its_sigma():
    from trn.detect.detectors import SimulatedDetector

    rng = np.random.default_rng(4)
    truths = [pd.DataFrame({"frame": f, "x": rng.uniform(10, 240, 60), "y": rng.uniform(10, 240, 60),
                            "a": rng.uniform(6, 30, 60), "b": 5.0, "theta_deg": 0.0}) for f in range(40)]  # fmt: skip
    truth = pd.concat(truths, ignore_index=True)
    exact = SimulatedDetector(sigma_px=0.0).detect(None, truths)
    m, _ = score_images(dict(enumerate(exact)), truth)
    assert m["recall"] == 1.0 and m["precision"] == 1.0 and m["radial_mean_px"] == 0.0
    noisy = SimulatedDetector(sigma_px=0.5, miss_rate=0.2, false_alarm_rate=0.1, seed=1).detect(None, truths)
    m, _ = score_images(dict(enumerate(noisy)), truth, tau_px=3.0)
    assert m["dx_std_px"] == pytest.approx(0.5, rel=0.08) and m["recall"] == pytest.approx(0.8, abs=0.03)
    assert m["false_alarms"] >= 0.8 * 0.1 * len(truth)
    with pytest.raises(ValueError, match="needs the true crater table"):
        SimulatedDetector().detect([np.zeros((4, 4))], None)


@pytest.mark.slow  # 60-85 s: a brief training of the challenge variant; `make test-slow` (CI runs it)
def test_challenge_variant_trains_on_a_gaussian_heatmap(tiny_dataset):
    from trn.detect.datasets import CraterSegmentationDataset

    ds = CraterSegmentationDataset(tiny_dataset, center_target="heatmap")
    sample = ds[0]
    heat = sample["mask"][1].numpy()
    assert 0.99 <= heat.max() <= 1.0 and 0.0 < heat.mean() < 0.2  # peaks at centers, soft elsewhere
    pl.seed_everything(0)
    data = CraterDataModule(tiny_dataset, val_fraction=0.2, batch_size=4, crop=64, center_target="heatmap")
    model = CraterDetector(lr=3e-3, center_target="heatmap", center_loss="smooth_l1", optimizer="adamw",
                           weight_decay=1e-5, scheduler="plateau", cosine=False)  # fmt: skip
    before, after, trainer = _train_briefly(model, data, limit_val_batches=1)
    assert after < 0.8 * before
    assert isinstance(trainer.lr_scheduler_configs[0].scheduler, torch.optim.lr_scheduler.ReduceLROnPlateau)
    assert isinstance(trainer.optimizers[0], torch.optim.AdamW)


def test_truncated_checkpoint_is_named_and_a_crater_free_image_gives_no_detections(tmp_path):
    shipped = Path(__file__).resolve().parent.parent / "models" / "unetpp_cpu" / "detector.ckpt"
    blob = shipped.read_bytes()
    (tmp_path / "half.ckpt").write_bytes(blob[: len(blob) // 2])
    with pytest.raises(ValueError, match="half.ckpt: not a readable weights-only checkpoint"):
        load_detector(tmp_path / "half.ckpt")
    model = load_detector(shipped)
    flat, empty = np.full((256, 256), 128, np.uint8), np.zeros((256, 256), np.uint8)
    for det in model.detect([flat, empty]):
        assert len(det) == 0 and list(det.columns) == ["x", "y", "a", "b", "theta_deg", "score"]


def test_the_frozen_inference_net_gives_the_modules_outputs_and_follows_weight_updates():
    torch.manual_seed(0)
    model = CraterDetector(encoder="tu-mobilenetv3_small_100", decoder_channels=(16, 8, 8, 8, 8)).eval()
    model.frozen_inference = True
    images = [np.random.default_rng(k).integers(0, 255, (64, 64), dtype=np.uint8) for k in range(2)]
    batch = torch.stack([to_tensors(im)["image"] for im in images])
    with torch.no_grad():
        eager = torch.sigmoid(model.net(batch)).numpy()
    fast = np.stack(list(model.probabilities(images, batch_size=2)))
    np.testing.assert_allclose(fast, eager, atol=1e-4)
    traced = model.inference_net(batch)[0]
    assert isinstance(traced, torch.jit.ScriptModule)
    with torch.no_grad():  # an optimizer's in-place step: the next call traces the new weights
        model.net.segmentation_head[0].bias.add_(3.0)
    assert model.inference_net(batch)[0] is not traced
    with torch.no_grad():
        after = torch.sigmoid(model.net(batch)).numpy()
    np.testing.assert_allclose(np.stack(list(model.probabilities(images, batch_size=2))), after, atol=1e-4)
    pickle.loads(pickle.dumps(model))  # the traced nets stay out of a pickled detector


def test_ring_refinement_stops_only_at_a_fixed_point():
    """refine_ring stops early once the same rim points are chosen twice (every further fit would repeat):
    what it returns from a start 1.5 px off is a fit that refining once more does not move, and the same
    fit as many more iterations give."""
    from trn.detect.extract import refine_ring

    rng = np.random.default_rng(3)
    t = rng.uniform(0, 2 * np.pi, 400)
    ring = np.stack([60 + 20 * np.cos(t), 70 + 17 * np.sin(t)], axis=1) + rng.normal(0, 0.4, (400, 2))
    touching = np.stack([85 + 6 * np.cos(t[:80]), 70 + 6 * np.sin(t[:80])], axis=1)  # a small crater's rim
    pts = np.vstack([ring, touching])
    start = ((61.5, 69.0), (38.0, 38.0), 0.0)
    fit = refine_ring(pts, start)
    assert fit is not None and abs(fit[0][0] - 60) < 0.5 and abs(fit[0][1] - 70) < 0.5
    again = refine_ring(pts, fit, iterations=1)
    np.testing.assert_allclose(np.hstack([again[0], again[1], again[2]]), np.hstack([fit[0], fit[1], fit[2]]))
    longer = refine_ring(pts, start, iterations=50)
    np.testing.assert_allclose(np.hstack([longer[0], longer[1], longer[2]]), np.hstack([fit[0], fit[1], fit[2]]))


def test_a_lower_relief_floor_makes_a_faint_crater_a_target_the_labels_rule_ignores(tmp_path):
    """task.patch_min_relief: a crater keeping 0.12 of a fresh one's relief is ignored (loss weight 0) under the
    labels' floor of 0.2 and is a target (a heat peak) from 0.05; a floor outside [0, 1] is named."""
    import cv2

    from trn.detect.catalog_targets import CatalogTargetsDataset
    from trn.tasks.train_detector import checked_relief

    (tmp_path / "images").mkdir()
    cv2.imwrite(str(tmp_path / "images" / "0.png"), np.full((64, 64), 120, np.uint8))
    pd.DataFrame({"frame": [0], "image": ["images/0.png"]}).to_parquet(tmp_path / "frames.parquet")
    craters = pd.DataFrame({"frame": [0, 0], "x": [20.0, 44.0], "y": [20.0, 44.0], "a": [6.0, 6.0],
                            "relief": [0.12, 0.6]})  # fmt: skip
    craters.to_parquet(tmp_path / "craters.parquet")
    labels, faint = (CatalogTargetsDataset(tmp_path, min_relief=m)[0]["mask"].numpy() for m in (0.2, 0.05))
    assert labels[1, 20, 20] == 0.0 and labels[3, 20, 20] == 0.0  # no peak, and no loss there either
    assert faint[1, 20, 20] > 0.9 and faint[3, 20, 20] == 1.0
    assert labels[1, 44, 44] > 0.9 and faint[1, 44, 44] > 0.9  # the fresh one is a target under both
    assert checked_relief(0.05) == 0.05
    with pytest.raises(ValueError, match=r"task.patch_min_relief=1.5: expected a number in \[0, 1\]"):
        checked_relief(1.5)


def test_catalog_targets_put_each_craters_peak_and_radius_where_the_labels_say(tiny_dataset, tmp_path):
    """The centernet targets of a dataset folder (task.data_source=scenes+dataset): a heat peak of 1 at every
    labelled crater's centre, its log-radius there; mixed with a scene bank, the folder's hold-out joins the
    validation set; a crater table without its radius column is named."""
    from trn.detect.catalog_targets import CatalogTargetsDataset, MixedDataModule
    from trn.detect.scenes import SceneDataModule, _make_one

    ds = CatalogTargetsDataset(tiny_dataset)
    craters = pd.read_parquet(tiny_dataset / "craters.parquet")
    for i in range(len(ds)):
        heat, logr = ds[i]["mask"][1].numpy(), ds[i]["mask"][2].numpy()
        here = craters[(craters["frame"] == ds.frames["frame"].iloc[i]) & (craters["a"] >= 2.5)]
        inside = here[(here["x"].between(1, 254)) & (here["y"].between(1, 254))]
        assert len(inside), "the fixture's frames show craters"
        for c in inside.itertuples():
            px, py = int(round(c.x)), int(round(c.y))
            assert heat[py, px] > 0.6  # the Gaussian's value at the nearest pixel (or a larger neighbour's)
        big = inside.loc[inside["a"].idxmax()]
        assert logr[int(round(big.y)), int(round(big.x))] == pytest.approx(np.log(big.a), abs=0.3)
    bank = tmp_path / "bank"
    bank.mkdir()
    for seed in (0, 1, 2):
        _make_one((bank, seed, 256))
    mixed = MixedDataModule(SceneDataModule(bank, val_fraction=0.34, batch_size=2), tiny_dataset, val_fraction=0.34)
    mixed.setup()
    assert (len(mixed.train_set), len(mixed.val_set)) == (2 + 4, 1 + 2)
    batch = next(iter(mixed.train_dataloader()))
    assert batch["image"].shape == (2, 3, 256, 256) and batch["mask"].shape == (2, 6, 256, 256)
    fewer = MixedDataModule(SceneDataModule(bank, val_fraction=0.34, batch_size=2), tiny_dataset, val_fraction=0.34,
                            max_patches=1)  # fmt: skip
    fewer.setup()
    assert (len(fewer.train_set), len(fewer.val_set)) == (2 + 1, 1 + 2)  # the hold-out is untouched
    with pytest.raises(ValueError, match="task.dataset_patches=0"):
        MixedDataModule(SceneDataModule(bank), tiny_dataset, max_patches=0)
    broken = tmp_path / "broken"
    broken.mkdir()
    pd.read_parquet(tiny_dataset / "frames.parquet").to_parquet(broken / "frames.parquet")
    craters.drop(columns="a").to_parquet(broken / "craters.parquet")
    with pytest.raises(ValueError, match=r"craters.parquet: missing column\(s\) \['a'\]"):
        CatalogTargetsDataset(broken)
