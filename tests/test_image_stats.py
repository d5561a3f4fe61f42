import numpy as np
import pytest

from trn.eval.image_stats import image_stats, power_spectrum


def _power_law_image(beta: float, n: int = 256, seed: int = 0) -> np.ndarray:
    """A random image whose power spectrum falls as f^-beta (random phases)."""
    rng = np.random.default_rng(seed)
    fy = np.fft.fftfreq(n)[:, None]
    fx = np.fft.fftfreq(n)[None, :]
    f = np.hypot(fy, fx)
    f[0, 0] = 1.0
    amp = f ** (-beta / 2.0)
    amp[0, 0] = 0.0
    phase = np.exp(2j * np.pi * rng.uniform(size=(n, n)))
    return 100.0 + np.real(np.fft.ifft2(amp * phase))


@pytest.mark.parametrize("beta", [0.0, 1.6, 3.0])
def test_the_spectral_slope_of_a_power_law_image_is_recovered(beta):
    slopes = [image_stats(_power_law_image(beta, seed=s))["spectral_slope"] for s in range(3)]
    assert np.mean(slopes) == pytest.approx(-beta, abs=0.15)


def test_fine_power_is_most_of_white_noise_and_little_of_a_steep_spectrum():
    white = image_stats(_power_law_image(0.0))["fine_power_fraction"]
    steep = image_stats(_power_law_image(3.0))["fine_power_fraction"]
    # white noise: the band f >= 1/8 holds ~ (0.5^2 - 0.125^2) / 0.5^2 of the ring area below Nyquist
    assert white > 0.8 and steep < 0.05


def test_dark_fraction_and_contrast_of_a_half_shadowed_image():
    img = np.full((64, 64), 100.0)
    img[:, :24] = 5.0  # below a quarter of the median (100)
    s = image_stats(img)
    assert s["dark_fraction"] == pytest.approx(24 / 64)
    assert s["relative_contrast"] == pytest.approx(img.std() / img.mean())


def test_a_bad_image_is_refused_with_its_shape():
    with pytest.raises(ValueError, match=r"\(8, 8\)"):
        power_spectrum(np.zeros((8, 8)))
