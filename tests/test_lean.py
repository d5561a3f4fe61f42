"""The centre-lean probe (trn.eval.lean) on constructed pairs: a lean that turns with the sun and differs by
size is recovered and removed on held-out images; a lean-free detector gains nothing."""

import numpy as np
import pandas as pd
import pytest

from trn.eval.lean import apply_lean, centre_stats, cross_validated, fit_lean, matched_offsets, offsets_from_run


def _pairs(lean_px: float, seed: int = 0, n: int = 4000) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    sun = rng.choice([30.0, 120.0, 210.0, 300.0], n)
    r = rng.uniform(5, 40, n)
    az = np.radians(sun)
    sign = np.where(r < 10, -1.0, 1.0)  # small and large craters lean apart, as the heat peaks and rim circles do
    dx = lean_px * sign * np.sin(az) + rng.normal(0, 0.3, n)
    dy = 0.5 * lean_px * np.cos(az) + rng.normal(0, 0.3, n)
    return pd.DataFrame({"frame": rng.integers(0, 100, n), "sun_azimuth_deg": sun, "r": r, "dx": dx, "dy": dy})


def test_a_lean_that_turns_with_the_sun_is_fitted_and_removed_on_held_out_images():
    table = _pairs(0.3)
    coef = fit_lean(table)
    small = coef[0]  # r < 6 px: dx on sin(az) is -0.3, dy on cos(az) is +0.15
    assert small[1, 0] == pytest.approx(-0.3, abs=0.05) and small[2, 1] == pytest.approx(0.15, abs=0.05)
    corrected = centre_stats(apply_lean(table, coef))
    assert abs(corrected["dx_mean_px"]) < 0.02
    cv = cross_validated(table)
    assert len(cv) == 8  # two folds x four suns
    assert (cv["radial_mean_px_after"] < cv["radial_mean_px_before"] - 0.02).all()
    assert (cv["dx_mean_px_after"].abs() < cv["dx_mean_px_before"].abs()).all()


def test_no_lean_no_gain():
    cv = cross_validated(_pairs(0.0, seed=1))
    assert (cv["radial_mean_px_after"] - cv["radial_mean_px_before"]).abs().max() < 0.01


def test_pairs_keep_only_framed_craters_of_the_scored_size():
    truth = pd.DataFrame({"x": [50.0, 3.0, 100.0], "y": [50.0, 50.0, 100.0], "a": [10.0, 10.0, 3.0]})
    det = truth.assign(x=truth["x"] + 0.5)
    pairs = matched_offsets(det, truth, (256, 256))
    assert len(pairs) == 1 and pairs["dx"].iloc[0] == pytest.approx(0.5)  # rim out of frame; 6 px across: left out


def test_a_folder_that_is_no_run_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="config.yaml"):
        offsets_from_run(tmp_path)


def test_the_figure_draws_a_line_per_sun(tmp_path):
    from trn.eval.lean import lean_figure

    fig = lean_figure(_pairs(0.3))
    assert [len(ax.get_lines()) for ax in fig.axes] == [5, 5]  # four suns and the zero line, in x and in y
    fig.savefig(tmp_path / "lean.png")
    assert (tmp_path / "lean.png").stat().st_size > 0
