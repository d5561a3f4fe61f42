"""The classical baseline behind the detector interface: OpenCV's Hough circle transform."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd

from trn.detect.extract import COLUMNS


def hough_craters(image: np.ndarray, min_radius: int = 3, max_radius: int = 60, param1: float = 120.0,
                  param2: float = 20.0, min_dist: float = 6.0) -> pd.DataFrame:  # fmt: skip
    """Circles in a grey uint8 image as detections (x, y, a = b = r, theta 0, score = accumulator rank)."""
    blurred = cv2.GaussianBlur(image, (5, 5), 1.2)
    circles = cv2.HoughCircles(blurred, cv2.HOUGH_GRADIENT, dp=1, minDist=min_dist, param1=param1, param2=param2,
                               minRadius=min_radius, maxRadius=max_radius)  # fmt: skip
    if circles is None:
        return pd.DataFrame(columns=COLUMNS)
    c = circles[0]
    score = 1.0 - np.arange(len(c)) / max(len(c), 1)
    return pd.DataFrame({"x": c[:, 0], "y": c[:, 1], "a": c[:, 2], "b": c[:, 2], "theta_deg": 0.0, "score": score})
