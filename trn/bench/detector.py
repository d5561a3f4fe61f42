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


SHIPPED = Path(__file__).resolve().parents[2] / "models" / "unetpp_real_cpu" / "detector.ckpt"
SHIPPED_THRESHOLD = 0.3
#: the detector for both Moons, timed as conf/detector/cnn_moon.yaml configures it for the navigation camera (one
#: scale, the image and its half-turned copy averaged)
BOTH_MOONS = SHIPPED.parents[1] / "unetpp_moon_cpu" / "detector.ckpt"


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
    if SHIPPED.is_file():  # the shipped detector end to end: network + its extraction, on lunar-looking scenes
        from trn.data.maps import normalize_percentile
        from trn.detect.detectors import CnnDetector
        from trn.world.scene import make_scene, shade_scene
        from trn.world.sensor import expose

        scenes = []
        for _ in range(4):
            sc = make_scene(rng, mare=False)
            counts = expose(shade_scene(sc, rng.uniform(0, 360), 20.0), rng)
            scenes.append(normalize_percentile(counts.astype(np.float32)))
        detector = CnnDetector(SHIPPED, center_threshold=SHIPPED_THRESHOLD)
        shipped = _rate(lambda: detector.detect(scenes * 4), 16, 2)
        print(
            f"  shipped detector ({SHIPPED.parent.name}), network + extraction: {shipped:7.1f} img/s "
            f"(target >= 20 img/s on 2 cores; {shipped / 20.0:.2f}x)"
        )
        out["shipped_detect_img_s"] = shipped
        from trn.detect.detectors import MultiScaleDetector

        # as eval_real runs it (detector=cnn_real_pyramid): the enlarged pass (4 tiles per tile) and test-time
        # flips (4 views each): ~20x the work of one pass, the price of its recall on small real craters
        pyramid = MultiScaleDetector(CnnDetector(SHIPPED, center_threshold=0.4, tta="flips"), 2.0, 10.0, 1.4)
        rate = _rate(lambda: pyramid.detect(scenes), 4, 1)
        print(f"  shipped detector as eval_real runs it (pyramid + test-time flips): {rate:7.2f} input img/s "
              f"({shipped / rate:.0f}x the cost of one pass)")  # fmt: skip
        out["shipped_pyramid_tta_img_s"] = rate
        if BOTH_MOONS.is_file():
            from hydra.utils import instantiate

            from trn.bench.navigation import _compose

            both = instantiate(_compose(["detector=cnn_moon", "logger=none"]).detector)
            rate = _rate(lambda: both.detect(scenes * 4), 16, 2)
            print(f"  detector for both Moons ({BOTH_MOONS.parent.name}) as the navigation camera runs it (+ half "
                  f"turn): {rate:7.1f} img/s ({rate / 20.0:.2f}x the 20 img/s target)")  # fmt: skip
            out["both_moons_rot180_img_s"] = rate
            # its extraction's share: the same without the rim-circle refinement of large peaks
            peaks_only = {k: v for k, v in both.extraction.items() if not k.startswith("rim_")}
            plain = CnnDetector(BOTH_MOONS, center_threshold=both.center_threshold, tta=both.tta, extraction=peaks_only)
            bare = _rate(lambda: plain.detect(scenes * 4), 16, 2)
            print(f"    the same without the rim-circle refinement: {bare:7.1f} img/s ({bare / rate:.1f}x)")
            out["both_moons_rot180_no_rim_refine_img_s"] = bare
    return out
