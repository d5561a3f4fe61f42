"""Monte Carlo statistics that say what they are: converged and lock-loss fractions, per-frame numbers over
the trials alive (with the count and the NEES band of that count), the regated fraction, `final` over the
converged trials, the spread between truth realizations."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from tests.test_nav import _trial_table
from trn.sim.summary import consistency_figure, nees_after_clean_matches, nees_band, per_frame, summarize

N = 10


def _four_trials_one_diverged():
    table = _trial_table(
        {
            0: [1000.0 - 100 * k for k in range(N)],  # ends at 100 m
            1: [50.0] * N,
            2: [300.0] * N,
            3: [3000.0, 9000.0, 250e3],  # diverged at frame 2: its later rows are NaN
        },
        N,
    )  # fmt: skip
    table["regated"] = np.where(table["err_pos"].notna(), 0.0, np.nan)
    return table


def test_one_diverged_trial_of_four_is_three_quarters_converged():
    table = _four_trials_one_diverged()
    stats = per_frame(table)
    m = summarize(table, stats, steady_fraction=0.2, converged_m=500.0)
    assert m["converged_fraction"] == pytest.approx(0.75)  # not 0.75 x 0.75
    assert m["lock_loss_fraction"] == pytest.approx(0.25) and m["diverged_trials"] == 1
    assert m["final_pos_mean_m"] == pytest.approx((100 + 50 + 300 + 250e3) / 4)  # the diverged one counts
    assert m["final_pos_mean_converged_m"] == pytest.approx((100 + 50 + 300) / 3)
    assert m["final_pos_rms_converged_m"] == pytest.approx(np.sqrt((100**2 + 50**2 + 300**2) / 3))
    assert m["final_vel_mean_converged_mps"] == pytest.approx((100 + 50 + 300) / 3 / 100)
    assert m["final_trials_alive"] == 3


def test_a_trial_that_ends_above_the_limit_has_lost_lock_without_stopping():
    table = _trial_table({0: [100.0] * N, 1: [800.0] * N}, N)
    m = summarize(table, per_frame(table), converged_m=500.0)
    assert m["converged_fraction"] == 0.5 and m["lock_loss_fraction"] == 0.5 and m["diverged_trials"] == 0
    assert m["final_pos_mean_converged_m"] == 100.0 and m["final_pos_mean_m"] == 450.0


def test_per_frame_numbers_are_over_the_trials_alive_with_their_count_and_band():
    table = _four_trials_one_diverged()
    stats = per_frame(table)
    assert stats["trials_alive"].tolist() == [4, 4, 4] + [3] * (N - 3)
    assert stats["mean_pos"].iloc[5] == pytest.approx((500 + 50 + 300) / 3)  # not divided by 4
    np.testing.assert_allclose(stats.loc[0, ["nees_lo", "nees_hi"]], nees_band(4))
    np.testing.assert_allclose(stats.loc[N - 1, ["nees_lo", "nees_hi"]], nees_band(3))
    assert nees_band(3)[1] > nees_band(4)[1]  # fewer trials, wider band
    lo, hi = nees_band(np.array([0, 3]))
    assert np.isnan(lo[0]) and hi[1] == pytest.approx(nees_band(3)[1])
    # The figure draws that band and the count (smoke: it builds with a stopped trial).
    fig = consistency_figure(stats, "four trials")
    assert "3 alive at the end" in fig.axes[0].get_legend().get_texts()[0].get_text()
    plt.close(fig)


def test_regated_fraction_per_frame_and_over_the_trial_frames_that_ran():
    table = _four_trials_one_diverged()
    ran = table["err_pos"].notna()
    # Trial 3 regated at each of its 3 frames, trial 0 at frames 0 and 1; the NaN rows after the stop don't count.
    table.loc[ran & (table["trial"] == 3), "regated"] = 1.0
    table.loc[(table["trial"] == 0) & (table["frame"] < 2), "regated"] = 1.0
    stats = per_frame(table)
    assert stats["regated_fraction"].tolist()[:4] == [0.5, 0.5, 0.25, 0.0]
    m = summarize(table, stats)
    assert m["regated_fraction"] == pytest.approx(5 / (3 * N + 3))
    assert np.isnan(summarize(table.drop(columns="regated"), stats)["regated_fraction"])


def test_realizations_and_their_spread_with_and_without_the_column():
    errors = {0: [100.0] * N, 1: [120.0] * N, 2: [300.0] * N, 3: [340.0] * N}
    table = _trial_table(errors, N)
    stats = per_frame(table)
    m = summarize(table, stats)  # no column: one truth, no spread
    assert m["realizations"] == 1 and np.isnan(m["between_realization_std_m"])
    table["realization"] = table["trial"] % 2  # trials 0, 2 flew truth 0; 1, 3 truth 1
    m = summarize(table, stats)
    assert m["realizations"] == 2
    assert m["between_realization_std_m"] == pytest.approx(np.std([200.0, 230.0], ddof=1))
    table["realization"] = 0
    m = summarize(table, stats)
    assert m["realizations"] == 1 and np.isnan(m["between_realization_std_m"])


def test_nees_band_of_one_trial_per_truth_counts_only_independent_trials():
    """Four trials on two truths: trials 0, 1 (one per truth) are consistent (NEES 6); trials 2, 3 are far over.
    Over all four the band is missed everywhere; over one per truth it holds everywhere."""
    table = _trial_table({k: [100.0] * N for k in range(4)}, N)
    table["realization"] = table["trial"] % 2
    table["nees"] = np.where(table["trial"] < 2, 6.0, 60.0)
    m = summarize(table, per_frame(table))
    assert m["nees_in_band_fraction"] == 0.0
    assert m["nees_in_band_fraction_one_per_truth"] == 1.0
    assert np.isnan(
        summarize(table.drop(columns="realization"), per_frame(table))["nees_in_band_fraction_one_per_truth"]
    )


def test_the_steady_states_nees_band_is_counted_beside_the_whole_runs():
    """NEES far over its band for the first 70 % of the frames, 6 after: the whole run's fraction is the 30 %,
    the steady state's (the last 20 %) all of it."""
    table = _trial_table({k: [100.0] * N for k in range(4)}, N)
    late = table["frame"] >= int(0.7 * N)
    table["nees"] = np.where(late, 6.0, 60.0)
    m = summarize(table, per_frame(table), steady_fraction=0.2)
    assert m["nees_in_band_fraction"] == pytest.approx(late.groupby(table["frame"]).first().mean())
    assert m["steady_nees_in_band_fraction"] == 1.0
    table["nees"] = 60.0
    assert summarize(table, per_frame(table), steady_fraction=0.2)["steady_nees_in_band_fraction"] == 0.0


def test_nees_after_a_wrong_match_is_told_apart_from_the_clean_frames():
    n = 200
    frames = np.tile(np.arange(n), 2)
    table = {"trial": np.repeat([0, 1], n), "frame": frames, "used": np.full(2 * n, 4), "correct": np.full(2 * n, 4),
             "nees": np.full(2 * n, 6.0)}  # fmt: skip
    table = pd.DataFrame(table)
    wrong = (table["trial"] == 1) & (table["frame"] == 120)
    table.loc[wrong, "correct"] = 3  # one wrong match in trial 1 at frame 120 ...
    after = (table["trial"] == 1) & (table["frame"] >= 120) & (table["frame"] < 180)
    table.loc[after, "nees"] = 20.0  # ... and the 60 frames from it overconfident
    m = nees_after_clean_matches(table, first_frame=100, window=60)
    assert m["steady_nees_clean_mean"] == pytest.approx(6.0)
    assert m["steady_nees_after_wrong_mean"] == pytest.approx(20.0)
    assert m["steady_clean_fraction"] == pytest.approx((200 - 60) / 200)
    assert m["steady_unfed_fraction"] == 0.0
    # Trial 0 uses no fix from frame 100 on and its error grows: from frame 159 (60 frames without one) it is
    # neither clean nor after a wrong match, and its unfed frames leave the clean mean at 6.
    table.loc[(table["trial"] == 0) & (table["frame"] >= 100), ["used", "correct"]] = 0
    table.loc[(table["trial"] == 0) & (table["frame"] >= 159), "nees"] = 500.0
    m = nees_after_clean_matches(table, first_frame=100, window=60)
    assert m["steady_nees_clean_mean"] == pytest.approx(6.0)
    assert m["steady_unfed_fraction"] == pytest.approx(41 / 200)
    assert m["steady_clean_fraction"] == pytest.approx((59 + 40) / 200)  # trial 0 to frame 158, trial 1 as above


def test_local_axes_split_a_known_error_and_find_a_shared_bias():
    from trn.geo.frames import local_axes
    from trn.sim.montecarlo import LOCAL_COLUMNS, _local_parts
    from trn.sim.summary import shared_error_sem

    xt = np.array([10.0, 1600.0, 0.0, 1.8e6, 0.0, 0.0])  # over the x axis, flying +y (and climbing)
    T = local_axes(xt[:3], xt[3:6])
    assert np.allclose(T @ T.T, np.eye(3)) and np.allclose(T[0], [1, 0, 0]) and np.allclose(T[1], [0, 1, 0])
    x = xt + np.array([0.0, 0.2, 0.0, 30.0, 0.0, -40.0])  # velocity 0.2 m/s along track; 30 m up, 40 m cross
    P = np.diag([0.1**2] * 3 + [20.0**2] * 3)
    parts = dict(zip(LOCAL_COLUMNS, _local_parts(x, P, xt, True), strict=True))
    assert parts["err_vel_along"] == pytest.approx(0.2) and parts["nees_vel_along"] == pytest.approx(4.0)
    assert parts["err_pos_up"] == pytest.approx(30.0) and parts["err_pos_cross"] == pytest.approx(-40.0)
    assert parts["nees_pos_cross"] == pytest.approx(4.0) and parts["nees_vel_up"] == pytest.approx(0.0)
    # 40 truths x 2 trials: a bias of 0.05 m/s every truth shares, spread 0.1 between truths
    rng = np.random.default_rng(0)
    rows = []
    for trial in range(80):
        b = 0.05 + 0.1 * np.random.default_rng(trial % 40).normal()
        rows += [{"trial": trial, "realization": trial % 40, "frame": k, "err_vel_along": b + 0.01 * rng.normal()}
                 for k in range(10)]  # fmt: skip
    sem = shared_error_sem(pd.DataFrame(rows), first_frame=5)["steady_err_vel_along_sem"]
    assert sem == pytest.approx(0.1 / np.sqrt(40), rel=0.3)
