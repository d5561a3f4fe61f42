"""Detector speed on this machine, side by side in one run: inference and training images/s of the CPU
default (`unetpp_cpu`) and of the paper's ResNet50 U-Net++ (`unetpp_r50_paper`, random weights: speed
does not depend on them), the Hough baseline's images/s, and the ellipse extraction's images/s with and
without its rim-only circles, all on 256x256 images."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
import torch

from trn.detect.extract import extract_craters
from trn.detect.hough import hough_craters
from trn.detect.model import CraterDetector

MODELS = {
    "unetpp_cpu": {"encoder": "tu-mobilenetv3_small_100", "decoder_channels": (64, 32, 16, 8, 8)},
    "unetpp_r50_paper": {"encoder": "resnet50", "decoder_channels": (256, 128, 64, 32, 16)},
}


MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
#: the default detector since 2026-12-24 (detector=cnn_moon), timed as conf/detector/cnn_moon.yaml configures it
DEFAULT = MODELS_DIR / "unetpp_moon_cpu" / "detector.ckpt"
#: the real-image network it was fine-tuned from, at eval_real's single-pass threshold
REAL = MODELS_DIR / "unetpp_real_cpu" / "detector.ckpt"
REAL_THRESHOLD = 0.3


def _rate(fn, n_images: int, repeats: int) -> float:
    fn()  # warm-up
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return n_images * repeats / (time.perf_counter() - start)


def run(batch: int = 8) -> dict[str, float]:
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    images = []  # crater-like scenes for Hough: shaded discs on a mildly noisy background
    for _ in range(16):
        im = np.full((256, 256), 120, np.uint8)
        for _ in range(40):
            c, r = rng.integers(0, 256, 2), int(rng.integers(3, 30))
            cv2.circle(im, (int(c[0]), int(c[1])), r, 60, -1)
            cv2.circle(im, (int(c[0] + r // 3), int(c[1])), max(1, r * 2 // 3), 170, -1)
        images.append(np.clip(im + rng.normal(0, 6, im.shape), 0, 255).astype(np.uint8))
    x = torch.randn(batch, 3, 256, 256)
    y = (torch.rand(batch, 2, 256, 256) > 0.9).float()
    out: dict[str, float] = {}
    print(f"detector: 256x256 images, batch {batch}, {torch.get_num_threads()} torch threads")
    for name, arch in MODELS.items():
        model = CraterDetector(**arch, encoder_weights=None)
        model.eval()
        with torch.no_grad():
            infer = _rate(lambda m=model: m(x), batch, 2 if name == "unetpp_cpu" else 1)
        model.train()
        opt = torch.optim.Adam(model.parameters(), 1e-3)

        def step(m=model, o=opt):
            loss = m.loss(m(x), y)
            o.zero_grad()
            loss.backward()
            o.step()

        train = _rate(step, batch, 2 if name == "unetpp_cpu" else 1)
        params = sum(p.numel() for p in model.parameters()) / 1e6
        print(f"  {name:<17} {params:5.2f} M params   inference {infer:7.2f} img/s   training {train:6.2f} img/s")
        out[f"{name}_infer_img_s"], out[f"{name}_train_img_s"] = infer, train
    hough = _rate(lambda: [hough_craters(im) for im in images], len(images), 3)
    print(f"  hough baseline                     {hough:7.1f} img/s")
    train_ratio = out["unetpp_cpu_train_img_s"] / out["unetpp_r50_paper_train_img_s"]
    infer_ratio = out["unetpp_cpu_infer_img_s"] / out["unetpp_r50_paper_infer_img_s"]
    print(f"  ratios: unetpp_cpu trains {train_ratio:.1f}x and infers {infer_ratio:.1f}x as fast as the paper's model")
    out["hough_img_s"] = hough
    maps = []  # rim rings and center disks as a trained network's probabilities would draw them
    for _ in range(16):
        rim, center = np.zeros((256, 256), np.float32), np.zeros((256, 256), np.float32)
        for _ in range(30):
            c, r = rng.uniform(10, 246, 2), float(rng.uniform(3, 60))
            cv2.circle(rim, (int(c[0] * 16), int(c[1] * 16)), int(r * 16), 1.0, 3, cv2.LINE_AA, 4)
            if r < 25:  # large craters' centers missed, as the network misses them
                cv2.circle(center, (int(c[0] * 16), int(c[1] * 16)), 32, 1.0, -1, cv2.LINE_AA, 4)
        maps.append((rim, center))
    plain = _rate(lambda: [extract_craters(r, c, rim_only_min_px=None) for r, c in maps], len(maps), 3)
    full = _rate(lambda: [extract_craters(r, c) for r, c in maps], len(maps), 3)
    print(
        f"  extraction: centers only {plain:7.1f} img/s, with rim-only circles {full:7.1f} img/s "
        f"({plain / full:.1f}x the cost)"
    )
    out["extract_centers_img_s"], out["extract_full_img_s"] = plain, full
    if DEFAULT.is_file() and REAL.is_file():  # the detectors end to end: network + extraction, lunar-looking scenes
        from hydra.utils import instantiate

        from trn.bench.navigation import _compose
        from trn.data.maps import normalize_percentile
        from trn.detect.datasets import to_tensors
        from trn.detect.detectors import CnnDetector, MultiScaleDetector
        from trn.geo.cameras import nadir_pose
        from trn.geo.frames import latlonalt_to_xyz
        from trn.world.scene import make_scene, shade_scene
        from trn.world.sensor import expose

        scenes = []
        for _ in range(4):
            sc = make_scene(rng, mare=False)
            counts = expose(shade_scene(sc, rng.uniform(0, 360), 20.0), rng)
            scenes.append(normalize_percentile(counts.astype(np.float32)))
        # the default detector (conf/run.yaml: detector=cnn_moon) as its config runs it for the navigation camera
        cfg = _compose(["logger=none"])
        default = instantiate(cfg.detector)
        rate = _rate(lambda: default.detect(scenes * 4), 16, 2)
        print(f"  default detector ({DEFAULT.parent.name}, detector=cnn_moon: one scale + half turn + rim-circle "
              f"refinement): {rate:7.1f} img/s (target >= 20 img/s on 2 cores; {rate / 20.0:.2f}x)")  # fmt: skip
        out["default_detect_img_s"] = rate

        # the default as published until session 34 -- a float32 network and the circle search's first grid at
        # r/15 at every radius -- and each of the two changes alone, in the same run
        def variant(precision: str, grid: float | None) -> CnnDetector:
            return CnnDetector(DEFAULT, center_threshold=default.center_threshold, tta=default.tta,
                               precision=precision, extraction={**default.extraction, "rim_grid_px": grid},
                               batch_size=default.batch_size)  # fmt: skip

        published, alone = variant("fp32", None), {}
        was = _rate(lambda: published.detect(scenes * 4), 16, 2)
        for name, (precision, grid) in {"bf16": ("bf16", None), "1 px grid": ("fp32", 1.0)}.items():
            other = variant(precision, grid)
            alone[name] = _rate(lambda d=other: d.detect(scenes * 4), 16, 2)
        print(f"    as published until session 34 (detector.precision=fp32 detector.extraction.rim_grid_px=null): "
              f"{was:7.1f} img/s (the default {rate / was:.2f}x that); with bf16 alone {alone['bf16']:7.1f}, "
              f"the 1 px first grid alone {alone['1 px grid']:7.1f} img/s")  # fmt: skip
        out["published_fp32_detect_img_s"] = was
        out["fp32_grid1_detect_img_s"], out["bf16_fine_grid_detect_img_s"] = alone["1 px grid"], alone["bf16"]
        # the forward pass alone (a batch of 4 bench scenes, one view), float32 against the bf16 copy
        batch4 = torch.stack([to_tensors(im)["image"] for im in scenes])
        with torch.no_grad():
            net32 = _rate(lambda: published.model._maps(batch4), 4, 4)
            net16 = _rate(lambda: default.model._maps(batch4), 4, 4)
        print(f"    its forward pass alone: float32 {net32:7.1f} img/s, bf16 {net16:7.1f} img/s ({net16 / net32:.2f}x)")
        out["default_net_fp32_img_s"], out["default_net_bf16_img_s"] = net32, net16
        # the same on what it navigates over: 16 patches of the default world's held-out band as its camera renders
        # them (a fresh clone draws the world's catalog and these tiles first, ~2 min). The scenes above are
        # NAC-like: many more craters of >= 10 px per image, each a rim-circle search; these are the target's.
        world_map, camera = instantiate(cfg.map), instantiate(cfg.camera)
        rng_band = np.random.default_rng(1)
        patches = []
        for lat, lon in zip(rng_band.uniform(-25, 25, 16), rng_band.uniform(150, 180, 16), strict=True):
            pose = nadir_pose(latlonalt_to_xyz(np.radians(lat), np.radians(lon), 100e3))
            patches.append(normalize_percentile(world_map.render(camera, pose), **cfg.data.normalize))
        if hasattr(world_map, "close"):
            world_map.close()
        band = _rate(lambda: default.detect(patches), 16, 2)
        print(f"    the same on 16 patches of the default world's held-out band as flown (world=moonlike, "
              f"map=world_sensed): {band:7.1f} img/s ({band / 20.0:.2f}x the target)")  # fmt: skip
        out["default_detect_band_img_s"] = band
        # the Monte Carlo's render + detect path (trn.sim.setup) traces and freezes a float32 network once (batch
        # norms folded, convolution + activation fused); the default's bf16 copy runs as it is (not traced), so
        # here the detector as published, frozen, as the Monte Carlo ran it until session 34
        published.frozen_inference = True
        frozen = _rate(lambda: published.detect(scenes * 4), 16, 2)
        frozen_band = _rate(lambda: published.detect(patches), 16, 2)
        print(f"    as published until session 34, frozen, as the Monte Carlo ran it: {frozen:7.1f} img/s on the "
              f"scenes, {frozen_band:7.1f} img/s on the band patches (the default {rate / frozen:.2f}x, "
              f"{band / frozen_band:.2f}x that)")  # fmt: skip
        out["published_frozen_detect_img_s"], out["published_frozen_detect_band_img_s"] = frozen, frozen_band
        # the forward pass's batch: detector=cnn_moon runs 4 images at a time (16 until session 30: on 2 cores the
        # larger batch's activations outgrow the caches)
        big = CnnDetector(DEFAULT, center_threshold=default.center_threshold, tta=default.tta,
                          extraction=dict(default.extraction), batch_size=16,
                         precision=default.precision)  # fmt: skip
        big_band = _rate(lambda: big.detect(patches), 16, 2)
        print(f"    the same in batches of 16 (the setting until session 30) on the band patches: {big_band:7.1f} "
              f"img/s (batches of {default.batch_size}: {band / big_band:.2f}x that)")  # fmt: skip
        out["default_detect_band_batch16_img_s"] = big_band
        # the candidate with a verifier on its peaks (detector=cnn_moon_verified, trn.detect.verify): more peaks
        # drawn (from heat 0.12), each read by a small classifier before the refinement
        verified = instantiate(_compose(["logger=none", "detector=cnn_moon_verified"]).detector)
        checked = _rate(lambda: verified.detect(patches), 16, 2)
        checked_scenes = _rate(lambda: verified.detect(scenes * 4), 16, 2)
        # (it refines only the peaks it keeps: on the crowded scenes fewer circle searches than the default's)
        print(f"    with its verifier (detector=cnn_moon_verified): {checked:7.1f} img/s on the band patches "
              f"({checked / 20.0:.2f}x the target; {checked / band:.2f}x the default's rate), {checked_scenes:7.1f} "
              f"on the scenes ({checked_scenes / rate:.2f}x the default's)")  # fmt: skip
        out["verified_detect_band_img_s"], out["verified_detect_img_s"] = checked, checked_scenes
        # its parts' shares: without the rim-circle refinement of large peaks, and without the half turn as well
        peaks_only = {k: v for k, v in default.extraction.items() if not k.startswith("rim_")}
        plain = CnnDetector(DEFAULT, center_threshold=default.center_threshold, tta=default.tta, extraction=peaks_only,
                            precision=default.precision)  # fmt: skip
        bare = _rate(lambda: plain.detect(scenes * 4), 16, 2)
        print(f"    the same without the rim-circle refinement: {bare:7.1f} img/s ({bare / rate:.1f}x)")
        out["default_no_rim_refine_img_s"] = bare
        once = CnnDetector(DEFAULT, center_threshold=default.center_threshold, tta="none", extraction=peaks_only,
                           precision=default.precision)  # fmt: skip
        single = _rate(lambda: once.detect(scenes * 4), 16, 2)
        print(f"    ... and without the half turn (one pass of the network): {single:7.1f} img/s "
              f"({single / rate:.1f}x)")  # fmt: skip
        out["default_single_pass_img_s"] = single
        real = CnnDetector(REAL, center_threshold=REAL_THRESHOLD)
        shipped = _rate(lambda: real.detect(scenes * 4), 16, 2)
        print(f"  real-image detector ({REAL.parent.name}), one pass + the extractor's defaults: {shipped:7.1f} img/s")
        out["real_detect_img_s"] = shipped
        # as eval_real runs it (detector=cnn_real_pyramid): the enlarged pass (4 tiles per tile) and test-time
        # flips (4 views each): ~20x the work of one pass, the price of its recall on small real craters
        pyramid = MultiScaleDetector(CnnDetector(REAL, center_threshold=0.4, tta="flips"), 2.0, 10.0, 1.4)
        rate = _rate(lambda: pyramid.detect(scenes), 4, 1)
        print(f"  real-image detector as eval_real runs it (pyramid + test-time flips): {rate:7.2f} input img/s "
              f"({shipped / rate:.0f}x the cost of one pass)")  # fmt: skip
        out["real_pyramid_tta_img_s"] = rate
    return out
