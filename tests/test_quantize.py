"""The int8 network (trn.detect.quantize): calibrated, saved and loaded to the same network; close to the
float one; refused by name when absent or made from another checkpoint. The bf16 copy (detector.precision=bf16):
the float network's peaks. And the render's bilinear sampler against scipy's."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
import torch
from scipy.ndimage import map_coordinates

from trn.data.maps import bilinear
from trn.detect.datasets import to_tensors
from trn.detect.detectors import CnnDetector
from trn.detect.model import CraterDetector, export_detector, load_detector
from trn.detect.quantize import int8_path, load_int8, quantize_int8, save_int8

SHIPPED = Path(__file__).resolve().parents[1] / "models" / "unetpp_cpu" / "detector.ckpt"
REAL = Path(__file__).resolve().parents[1] / "models" / "unetpp_real_cpu" / "detector.ckpt"


def crater_scene(seed: int, size: int = 256) -> np.ndarray:
    """A grey uint8 scene of shaded bowls (dark on the sun side, bright opposite) on smoothed noise."""
    rng = np.random.default_rng(seed)
    img = cv2.GaussianBlur(rng.normal(128, 30, (size, size)).astype(np.float32), (0, 0), 3)
    for _ in range(25):
        x, y, r = rng.uniform(20, size - 20), rng.uniform(20, size - 20), rng.uniform(4, 25)
        cv2.ellipse(img, (int(x), int(y)), (int(r), int(r)), 0, 90, 270, 40, -1)
        cv2.ellipse(img, (int(x), int(y)), (int(r), int(r)), 0, -90, 90, 200, 2)
    return np.clip(img, 0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """A copy of the shipped checkpoint (its int8 file written beside it, not beside the real one) and its
    int8 network calibrated on four scenes."""
    folder = tmp_path_factory.mktemp("int8")
    ckpt = Path(shutil.copy(SHIPPED, folder / "detector.ckpt"))
    model = load_detector(ckpt)
    calibration = torch.stack([to_tensors(crater_scene(s))["image"] for s in range(4)])
    qnet = quantize_int8(model.net, calibration)
    save_int8(qnet, ckpt)
    return ckpt, model, qnet


def test_the_saved_int8_network_loads_as_the_one_calibrated(shipped):
    ckpt, model, qnet = shipped
    x = torch.stack([to_tensors(crater_scene(s))["image"] for s in (10, 11)])
    loaded = load_int8(model.net, ckpt)
    with torch.no_grad():
        assert torch.equal(loaded(x), qnet(x))


def test_the_int8_detector_stays_close_to_the_float_one(shipped):
    ckpt, _, _ = shipped
    images = [crater_scene(s) for s in (20, 21, 22)]
    fp32, int8 = (CnnDetector(ckpt, precision=p) for p in ("fp32", "int8"))
    a = np.stack(list(fp32.model.probabilities(images)))
    b = np.stack(list(int8.model.probabilities(images)))
    assert a.shape == b.shape
    assert np.abs(a - b).mean() < 0.02  # per-pixel probability (a wrong scale would be ~0.3)
    assert not np.array_equal(a, b)  # it is the int8 network that ran


def test_int8_refused_by_name_when_absent_or_made_from_another_checkpoint(shipped, tmp_path):
    ckpt, model, _ = shipped
    other = export_detector(CraterDetector(encoder="tu-mobilenetv3_small_100", decoder_channels=(64, 32, 16, 8, 8)),
                            tmp_path / "other.ckpt")  # fmt: skip
    with pytest.raises(FileNotFoundError, match=r"other_int8|detector_int8.*task=quantize"):
        load_int8(load_detector(other).net, other)
    shutil.copy(int8_path(ckpt), int8_path(other))
    with pytest.raises(ValueError, match="another checkpoint"):
        load_int8(load_detector(other).net, other)
    int8_path(other).write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="not a readable int8 network"):
        load_int8(load_detector(other).net, other)
    with pytest.raises(ValueError, match="detector.precision='fp16'"):
        CnnDetector(ckpt, precision="fp16")


def test_bilinear_sampling_matches_scipy_to_float32_rounding():
    rng = np.random.default_rng(0)
    for shape in [(40, 50), (1, 7), (9, 1)]:
        block = rng.random(shape).astype(np.float32)
        rows = rng.uniform(-2, shape[0] + 1, 5000)  # beyond the edges too: clamped
        cols = rng.uniform(-2, shape[1] + 1, 5000)
        expected = map_coordinates(block, [rows, cols], order=1, mode="nearest")
        np.testing.assert_allclose(bilinear(block, rows, cols), expected, atol=1e-6)


def test_the_side_by_side_scores_on_constructed_detections():
    from trn.tasks.quantize import agreement, truth_scores

    truth = {"x": np.array([50.0, 120.0, 200.0, 3.0]), "y": np.array([60.0, 128.0, 90.0, 3.0]),
             "a": np.array([8.0, 20.0, 4.0, 10.0]), "catalog_row": np.arange(4)}  # fmt: skip
    # the third is too small (8 px across), the fourth's rim leaves the frame: two craters count
    exact = pd.DataFrame({"x": truth["x"], "y": truth["y"]})
    s = truth_scores([exact], [truth])
    assert s["catalog_craters"] == 2 and s["recall"] == 1.0 and s["centre_error_std_px"] == 0.0
    shifted = exact.assign(x=exact["x"] + 3.0)  # beyond the 2 px rule
    assert truth_scores([shifted], [truth])["recall"] == 0.0
    near = exact.assign(x=exact["x"] + np.array([0.5, -0.5, 0.0, 0.0]))
    assert truth_scores([near], [truth])["centre_error_std_px"] == pytest.approx(np.std([0.5, -0.5, 0, 0]))
    a = agreement([exact], [exact])
    assert a["kept_fraction"] == 1.0 and a["count_ratio"] == 1.0 and a["centre_shift_std_px"] == 0.0
    b = agreement([exact], [shifted.iloc[:2]])
    assert b["kept_fraction"] == 0.0 and b["count_ratio"] == 0.5


def test_a_centernet_checkpoint_quantizes_and_its_int8_peaks_stay_the_float_ones(tmp_path):
    ckpt = Path(shutil.copy(REAL, tmp_path / "detector.ckpt"))
    model = load_detector(ckpt)
    assert model.head == "centernet"
    save_int8(quantize_int8(model.net, torch.stack([to_tensors(crater_scene(s))["image"] for s in range(4)])), ckpt)
    images = [crater_scene(s) for s in (30, 31)]
    found = {p: CnnDetector(ckpt, center_threshold=0.3, precision=p).detect(images) for p in ("fp32", "int8")}
    assert sum(map(len, found["fp32"])) >= 10  # the shaded bowls are found
    for a, b in zip(found["fp32"], found["int8"], strict=True):
        assert abs(len(a) - len(b)) <= max(2, 0.2 * len(a))
        d = np.hypot(a.x.to_numpy()[:, None] - b.x.to_numpy()[None], a.y.to_numpy()[:, None] - b.y.to_numpy()[None])
        assert np.median(d.min(axis=1)) < 1.0  # the same peaks, within a pixel


def test_the_bf16_detector_finds_the_float_ones_peaks_and_leaves_its_weights_alone():
    images = [crater_scene(s) for s in (40, 41)]
    fp32, bf16 = (CnnDetector(REAL, center_threshold=0.3, precision=p) for p in ("fp32", "bf16"))
    a, b = fp32.detect(images), bf16.detect(images)
    maps32, maps16 = (np.stack(list(d.model.probabilities(images))) for d in (fp32, bf16))
    assert maps16.dtype == np.float32 and not np.array_equal(maps32, maps16)  # the bf16 copy ran
    assert np.abs(maps32[:, 1] - maps16[:, 1]).max() < 0.05  # centre heat: bf16's 8-bit mantissa, not a wrong scale
    assert all(p.dtype == torch.float32 for p in bf16.model.net.parameters())  # training's weights stay float32
    assert sum(map(len, a)) >= 10
    for da, db in zip(a, b, strict=True):
        assert abs(len(da) - len(db)) <= max(2, 0.1 * len(da))
        d = np.hypot(da.x.to_numpy()[:, None] - db.x.to_numpy()[None], da.y.to_numpy()[:, None] - db.y.to_numpy()[None])
        assert np.median(d.min(axis=1)) < 0.1  # the same peaks, to a tenth of a pixel
    with pytest.raises(ValueError, match="detector.precision='fp16'"):
        CnnDetector(REAL, precision="fp16")
