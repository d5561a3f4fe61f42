"""The classical baseline behind the detector interface: OpenCV's Hough circle transform."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd

from trn.detect.extract import COLUMNS


def hough_craters(image: np.ndarray, min_radius: int = 3, max_radius: int = 60, param1: float = 120.0,
                  param2: float = 20.0, min_dist: float = 6.0, method: str = "gradient", blur: str = "gaussian",
                  dp: float = 1.0) -> pd.DataFrame:  # fmt: skip
    """Circles in a grey uint8 image as detections (x, y, a = b = r, theta 0, score = accumulator rank).
    method: "gradient" (cv2.HOUGH_GRADIENT) or "alt" (cv2.HOUGH_GRADIENT_ALT, param2 a circle
    'perfectness' in [0, 1]); blur: "gaussian" (5x5, sigma 1.2) or "median" (5x5)."""
    if method not in ("gradient", "alt") or blur not in ("gaussian", "median"):
        raise ValueError(f"detector: method={method!r} (gradient|alt), blur={blur!r} (gaussian|median)")
    blurred = cv2.medianBlur(image, 5) if blur == "median" else cv2.GaussianBlur(image, (5, 5), 1.2)
    mode = cv2.HOUGH_GRADIENT_ALT if method == "alt" else cv2.HOUGH_GRADIENT
    circles = cv2.HoughCircles(blurred, mode, dp=dp, minDist=min_dist, param1=param1, param2=param2,
                               minRadius=min_radius, maxRadius=max_radius)  # fmt: skip
    if circles is None:
        return pd.DataFrame(columns=COLUMNS)
    c = circles[0]
    score = 1.0 - np.arange(len(c)) / max(len(c), 1)
    return pd.DataFrame({"x": c[:, 0], "y": c[:, 1], "a": c[:, 2], "b": c[:, 2], "theta_deg": 0.0, "score": score})
