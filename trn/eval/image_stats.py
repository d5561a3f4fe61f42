"""An image's texture and shading as a few numbers, so synthetic scenes and real images can be set side by side
without a detector in the loop (the sim-to-real gap of issue 15, measured before any training is spent on it).

- `spectral_slope`: the slope of the radially averaged power spectrum, log P against log f, over 1/64-1/4
  cycles/px. Lunar topography is self-affine (Rosenburg et al. 2011: Hurst exponent H ~ 0.75-0.95 from LOLA),
  and a shaded self-affine surface has P ~ f^-(2H) (the shading follows the slopes): about -1.5 to -1.9; a
  smooth plain with a few crisp craters falls off faster, a saturated surface more slowly.
- `fine_power_fraction`: the share of the power (above 1/128 cycles/px) at f >= 1/8 cycles/px -- the texture
  under a few pixels: sub-resolution craters, roughness, noise.
- `dark_fraction`: the share of pixels below a quarter of the image's median -- cast shadow.
- `relative_contrast`: the pixels' standard deviation over their mean.
The last two depend on the product's stretch (a real PNG's offset and gamma are not known): compare their
distributions, not single images.
"""

from __future__ import annotations

import numpy as np

SLOPE_BAND = (1.0 / 64.0, 1.0 / 4.0)  # cycles/px
FINE_CUT = 1.0 / 8.0
COARSE_CUT = 1.0 / 128.0
DARK_OF_MEDIAN = 0.25


def power_spectrum(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(f, P): the radially averaged power spectrum of a 2D image (mean removed, Hann window), f in cycles/px,
    one value per integer radius of the spectrum (DC left out)."""
    img = np.asarray(image, float)
    if img.ndim != 2 or min(img.shape) < 16:
        raise ValueError(f"power_spectrum: expected a 2D image of at least 16 x 16 px, got shape {img.shape}")
    h, w = img.shape
    win = np.outer(np.hanning(h), np.hanning(w))
    F = np.fft.fftshift(np.fft.fft2((img - img.mean()) * win))
    P = np.abs(F) ** 2
    fy = (np.arange(h) - h // 2) / h
    fx = (np.arange(w) - w // 2) / w
    f = np.hypot(*np.meshgrid(fy, fx, indexing="ij"))
    n = min(h, w)
    ring = np.rint(f * n).astype(int)  # radius in units of 1/n cycles/px
    keep = (ring >= 1) & (ring < n // 2)
    total = np.bincount(ring[keep], weights=P[keep], minlength=n // 2)
    count = np.bincount(ring[keep], minlength=n // 2)
    k = np.arange(1, n // 2)
    return k / n, total[1:] / np.maximum(count[1:], 1)


def image_stats(image: np.ndarray) -> dict[str, float]:
    """The four numbers of this module's docstring for one grey image (any dtype)."""
    img = np.asarray(image, float)
    f, P = power_spectrum(img)
    band = (f >= SLOPE_BAND[0]) & (f <= SLOPE_BAND[1]) & (P > 0)
    slope = float(np.polyfit(np.log(f[band]), np.log(P[band]), 1)[0]) if band.sum() >= 3 else float("nan")
    ring = P * f  # a ring's power: its mean times its circumference
    above = ring[f >= COARSE_CUT].sum()
    fine = float(ring[f >= FINE_CUT].sum() / above) if above > 0 else float("nan")
    med = float(np.median(img))
    mean = float(img.mean())
    return {
        "spectral_slope": slope,
        "fine_power_fraction": fine,
        "dark_fraction": float(np.mean(img < DARK_OF_MEDIAN * med)) if med > 0 else float("nan"),
        "relative_contrast": float(img.std() / mean) if mean > 0 else float("nan"),
    }
