"""The labelled-image scorer (trn.eval.labelled) on constructed cases, and the score task end to end."""

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from tests.conftest import run_trn
from trn.eval.labelled import (
    LabelFormatError,
    challenge_image_score,
    gaussian_angle,
    match_craters,
    pooled_metrics,
    read_labels,
    score_image,
)


def craters(rng, n=40, lo=6.0, hi=60.0, size=800):
    r = np.exp(rng.uniform(np.log(lo), np.log(hi), n))
    return pd.DataFrame({"x": rng.uniform(0, size, n), "y": rng.uniform(0, size, n), "a": r, "b": r, "theta_deg": 0.0})


def test_perfect_detections_score_f1_one_and_challenge_100():
    lab = craters(np.random.default_rng(0))
    out, pairs = score_image(lab, lab.copy())
    m = pooled_metrics(pd.DataFrame([out]), pairs)
    assert m["precision"] == m["recall"] == m["f1"] == 1.0
    assert m["center_error_px_mean"] == 0.0
    assert m["challenge_score"] == pytest.approx(100.0)


def test_shifted_or_wrong_size_detections_fail_the_rule():
    lab = craters(np.random.default_rng(1))
    r = lab["a"].to_numpy()
    shifted = lab.assign(x=lab["x"] + 0.55 * r)  # just beyond 0.5 r
    out, _ = score_image(lab, shifted)
    assert out["tp"] == 0
    nearly = lab.assign(x=lab["x"] + 0.45 * r)  # just inside
    assert score_image(lab, nearly)[0]["tp"] == len(lab)
    too_big = lab.assign(a=lab["a"] * 1.55, b=lab["b"] * 1.55)
    in_window = (too_big["a"] <= 60).sum()
    out, _ = score_image(lab, too_big)
    assert out["tp"] == 0 and out["n_dets"] == in_window
    # shifted ellipses also fail the challenge's chi-square test
    assert challenge_image_score(lab, shifted) == 0.0


def test_matching_is_one_to_one_largest_label_first():
    lab = pd.DataFrame({"x": [100.0, 103.0], "y": [100.0, 100.0], "a": [20.0, 10.0], "b": [20.0, 10.0],
                        "theta_deg": 0.0})  # fmt: skip
    det = pd.DataFrame({"x": [101.0], "y": [100.0], "a": [14.0], "b": [14.0], "theta_deg": 0.0})
    li, di = match_craters(lab, det)  # the detection qualifies for both; the larger label takes it
    assert li.tolist() == [0] and di.tolist() == [0]


def test_scored_window_filters_labels_and_detections():
    lab = pd.DataFrame({"x": [50.0, 300.0], "y": [50.0, 300.0], "a": [3.0, 30.0], "b": [3.0, 30.0], "theta_deg": 0.0})
    out, _ = score_image(lab, lab.copy())
    assert out["n_labels"] == out["n_dets"] == out["tp"] == 1


def test_gaussian_angle_zero_for_identical_and_grows_with_offset():
    e = {"x": 10.0, "y": 20.0, "a": 8.0, "b": 5.0, "theta_deg": 30.0}
    assert gaussian_angle(e, e) == pytest.approx(0.0, abs=1e-6)
    d = [gaussian_angle(e, {**e, "x": 10.0 + s}) for s in (0.5, 1.0, 2.0, 4.0)]
    assert all(np.diff(d) > 0) and d[-1] < np.pi / 2
    rotated = gaussian_angle(e, {**e, "theta_deg": 120.0})
    assert rotated > 0.1


def test_both_label_formats_parse(tmp_path):
    box = tmp_path / "a.txt"
    box.write_text("ID,X,Y,W,H,C_X,CY\n0,10,20,8,12,14,26\n")
    df = read_labels(box)
    assert df.iloc[0][["x", "y", "a"]].tolist() == [14.0, 26.0, 5.0]
    tab = tmp_path / "b.txt"
    tab.write_text("ID\tX\tY\tW\tH\tC_X\tCY\n0\t10\t20\t8\t12\t14\t26\n")
    assert read_labels(tab).iloc[0]["a"] == 5.0
    nasa = tmp_path / "c.csv"
    nasa.write_text("ellipseCenterX(px),ellipseCenterY(px),ellipseSemimajor(px),ellipseSemiminor(px),"
                    "ellipseRotation(deg),inputImage,crater_classification\n5.5,6.5,9,7,45,img.png,4\n")  # fmt: skip
    df = read_labels(nasa)
    assert df.iloc[0][["x", "y", "a", "b", "theta_deg"]].tolist() == [5.5, 6.5, 9.0, 7.0, 45.0]
    assert df.iloc[0]["image"] == "img.png"


def test_bad_rows_and_headers_are_named(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("ID,X,Y,W,H,C_X,CY\n0,10,20,8,12,14,26\n1,10,20,x,12,14,26\n")
    with pytest.raises(LabelFormatError, match=r"bad.txt: line 3, column 'W'"):
        read_labels(bad)
    zero = tmp_path / "zero.txt"
    zero.write_text("ID,X,Y,W,H,C_X,CY\n0,10,20,0,12,14,26\n")
    with pytest.raises(LabelFormatError, match=r"zero.txt: line 2"):
        read_labels(zero)
    other = tmp_path / "other.csv"
    other.write_text("lat,lon\n1,2\n")
    with pytest.raises(LabelFormatError, match=r"other.csv: unknown label format"):
        read_labels(other)


def _labelled_folder(tmp_path: Path, rng) -> Path:
    """Two 320 px images with dark disks, labelled as CraterDANet boxes."""
    folder = tmp_path / "labelled"
    folder.mkdir()
    for k in range(2):
        im = np.full((320, 320), 180, np.uint8)
        rows = []
        for i, (x, y, r) in enumerate([(80, 80, 20), (220, 100, 30), (120, 230, 25), (250, 250, 15)]):
            cv2.circle(im, (x + 5 * k, y), r, 40, -1)
            rows.append(f"{i},{x + 5 * k - r},{y - r},{2 * r},{2 * r},{x + 5 * k},{y}")
        cv2.imwrite(str(folder / f"img{k}.png"), im)
        (folder / f"img{k}.txt").write_text("ID,X,Y,W,H,C_X,CY\n" + "\n".join(rows) + "\n")
    return folder


def test_score_task_runs_detectors_and_writes_tables(tmp_path, outdir):
    folder = _labelled_folder(tmp_path, np.random.default_rng(0))
    out = tmp_path / "pub"
    inline = (
        "{detector:{_target_:trn.detect.detectors.HoughDetector,method:alt,blur:median,dp:1.5,param1:200.0,"
        "param2:0.5,min_radius:6,max_radius:60,min_dist:10.0}}"
    )  # hough_alt, written inline
    res = run_trn("task=score", f"score.images={folder}", "detector=hough_alt", f"score.publish_dir={out}",
                  "score.publish=true", "+score.compare.hough2.detector=hough", f"+score.compare.inline={inline}",
                  "+score.compare.dropped=null",  # an entry set to null (e.g. an inherited one) is not run
                  "score.overlays=1", output_dir=outdir)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    scores = pd.read_csv(out / "scores.csv", index_col=0)
    assert list(scores.index) == ["trn", "hough2", "inline"]
    assert scores.loc["inline", "f1"] == pytest.approx(scores.loc["trn", "f1"])  # the same detector, configured inline
    assert scores.loc["trn", "recall"] > 0.5  # Hough finds dark disks on a flat field
    assert scores.loc["trn", "labels"] == 8
    assert (out / "overlay_0.png").is_file() and (out / "by_size.png").is_file()
    per_image = pd.read_csv(out / "per_image.csv")
    assert set(per_image["image"]) == {"img0.png", "img1.png"}
    assert "f1" in res.stdout
    assert not (Path.cwd() / "scores.csv").exists()  # job files go to the run folder


def test_score_task_names_missing_folder(tmp_path, outdir):
    res = run_trn("task=score", f"score.images={tmp_path / 'nope'}", "logger=none", output_dir=outdir)
    assert res.returncode != 0
    assert "score.images=" in res.stderr + res.stdout


def test_report_fills_generated_sections_from_the_published_run(tmp_path, outdir):
    from mlflow.tracking import MlflowClient

    from tests.conftest import sqlite_uri
    from trn.workflow.report import fill_generated_sections

    folder = _labelled_folder(tmp_path, np.random.default_rng(0))
    res = run_trn("task=score", "name=eval_real", f"score.images={folder}", "detector=hough_alt",
                  f"score.publish_dir={tmp_path / 'pub'}", "score.publish=true", "score.compare={}",
                  output_dir=outdir)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    doc = tmp_path / "CARD.md"
    doc.write_text("# card\nprose stays\n<!-- trn-report: eval_real -->\nstale\n<!-- /trn-report -->\ntail stays\n")
    client = MlflowClient(tracking_uri=sqlite_uri(outdir))
    assert fill_generated_sections(doc, client)
    text = doc.read_text()
    (run,) = client.search_runs([client.get_experiment_by_name("eval_real").experiment_id])
    assert run.info.run_id in text and "stale" not in text
    assert f"| F1 (6 <= r <= 60 px) | {run.data.metrics['f1']:.3f} |" in text
    assert text.startswith("# card\nprose stays\n") and text.endswith("<!-- /trn-report -->\ntail stays\n")
    assert not fill_generated_sections(doc, client)  # idempotent
    # a store without that run (a fresh clone's) keeps the section another store wrote, not a placeholder
    empty = MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'empty.db'}")
    assert not fill_generated_sections(doc, empty)
    assert doc.read_text() == text
    doc.write_text("<!-- trn-report: nope -->\n<!-- /trn-report -->\n")
    with pytest.raises(ValueError, match="unknown report 'nope'"):
        fill_generated_sections(doc, client)


def test_calibration_grid_recovers_a_radius_convention_and_thresholds(tmp_path):
    from trn.eval.labelled import calibration_grid

    folder = _labelled_folder(tmp_path, np.random.default_rng(0))
    rows = []
    for k in range(2):  # the labels, reported at 0.4 x their radius (outside the rule's 50 %), scores 0.3 / 0.8
        for i, (x, y, r) in enumerate([(80, 80, 20), (220, 100, 30), (120, 230, 25), (250, 250, 15)]):
            rows.append({"x": x + 5 * k, "y": y, "a": 0.4 * r, "b": 0.4 * r, "theta_deg": 0.0,
                         "score": 0.3 if i == 0 else 0.8, "image": f"img{k}.png"})  # fmt: skip
    dets = pd.DataFrame(rows)
    table = calibration_grid(dets, folder, [0.2, 0.5], [1.0, 1 / 0.4])
    at = lambda t, s: table[(table.center_threshold == t) & np.isclose(table.radius_scale, s)].iloc[0]  # noqa: E731
    assert at(0.2, 1.0)["recall"] == 0.0  # radii 60 % short: no match
    assert at(0.2, 1 / 0.4)["f1"] == pytest.approx(1.0)
    assert at(0.5, 1 / 0.4)["recall"] == pytest.approx(0.75)  # the 0.3-score craters dropped
    assert at(0.5, 1 / 0.4)["precision"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no score column"):
        calibration_grid(dets.drop(columns="score"), folder, [0.2], [1.0])


def test_calibrate_task_publishes_its_grid(tmp_path, outdir):
    from trn.detect.model import CraterDetector, export_detector

    folder = _labelled_folder(tmp_path, np.random.default_rng(0))
    ckpt = export_detector(CraterDetector(head="centernet"), tmp_path / "c.ckpt")
    out = tmp_path / "pub"
    res = run_trn("task=calibrate", f"task.images={folder}", "detector=cnn_real", f"detector.checkpoint={ckpt}",
                  "task.center_thresholds=[0.05,0.5]", "task.radius_scales=[1.0,1.2]", f"task.publish_dir={out}",
                  "task.publish=true", output_dir=outdir)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    table = pd.read_csv(out / "calibration.csv")
    assert len(table) == 4 and set(table["radius_scale"]) == {1.0, 1.2}
    assert (out / "calibration.png").is_file()
    assert "best: center_threshold=" in res.stdout
