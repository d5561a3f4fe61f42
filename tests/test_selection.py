"""The selection table (trn.eval.selection): the mean over a multirun's jobs per centre threshold, and errors
that name the folder or the detector."""

from __future__ import annotations

import json

import pytest

from trn.eval.selection import main, selection_table


def _job(folder, name: str, per_threshold: dict) -> None:
    folder.mkdir(parents=True)
    metrics = {"cnn_moon_catalog_in_frame_f1": 0.1}  # the detector's own threshold: not a row of the table
    for t, (r, p, s) in per_threshold.items():
        f1 = 2 * r * p / (r + p)
        metrics.update({f"{name}_at{t}_catalog_in_frame_recall": r, f"{name}_at{t}_catalog_in_frame_precision": p,
                        f"{name}_at{t}_catalog_in_frame_f1": f1, f"{name}_at{t}_radial_std_px": s})  # fmt: skip
    (folder / "metrics.json").write_text(json.dumps(metrics))


def test_the_table_is_the_mean_over_the_jobs_per_threshold(tmp_path, capsys):
    _job(tmp_path / "0", "cnn_moon", {"0.35": (0.8, 0.8, 0.30), "0.40": (0.6, 0.9, 0.40)})
    _job(tmp_path / "1", "cnn_moon", {"0.35": (0.6, 0.8, 0.50), "0.40": (0.4, 1.0, 0.20)})
    (tmp_path / "multirun.yaml").write_text("{}")  # a multirun folder's other files are not jobs
    table = selection_table(tmp_path)
    assert table["threshold"].tolist() == [0.35, 0.40] and table["jobs"].tolist() == [2, 2]
    first = table.iloc[0]
    assert first["recall"] == pytest.approx(0.7) and first["radial_std_px"] == pytest.approx(0.4)
    assert first["f1"] == pytest.approx((0.8 + 2 * 0.6 * 0.8 / 1.4) / 2)  # the mean of the jobs' F1s
    main([str(tmp_path)])
    assert "best F1 0.7429 at threshold 0.35" in capsys.readouterr().out


def test_a_folder_without_jobs_or_metrics_or_that_detector_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="no numbered job folders"):
        selection_table(tmp_path)
    (tmp_path / "0").mkdir()
    with pytest.raises(FileNotFoundError, match=r"job\(s\) without metrics.json"):
        selection_table(tmp_path)
    (tmp_path / "0").rmdir()
    _job(tmp_path / "0", "cnn_real", {"0.3": (0.5, 0.5, 0.4)})
    with pytest.raises(ValueError, match="no 'cnn_moon_at<t>_...' metrics"):
        selection_table(tmp_path)
    assert selection_table(tmp_path, "cnn_real")["f1"].tolist() == [pytest.approx(0.5)]
