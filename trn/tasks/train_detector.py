"""``+experiment=train_detector``: train the U-Net++ on the `train` dataset (built if needed), keep the
best checkpoint by validation loss, log to the job's MLflow run."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from pytorch_lightning.callbacks import ModelCheckpoint

from trn.config import job_dir
from trn.data.splits import dataset_folder
from trn.detect.catalog_targets import MixedDataModule
from trn.detect.datamodule import CraterDataModule
from trn.detect.model import export_detector, load_detector
from trn.detect.scenes import SceneDataModule, scene_bank_folder
from trn.eval.callbacks import LabelledImageScore

log = logging.getLogger(__name__)


def checked_relief(value) -> float:
    """A relief floor (a fraction of a fresh crater's rim-to-floor relief) in [0, 1], else an error naming
    `task.patch_min_relief` (its type is checked at start-up, trn.config_check)."""
    floor = float(value)
    if not 0.0 <= floor <= 1.0:
        raise ValueError(f"task.patch_min_relief={value!r}: expected a number in [0, 1] (null: data.labels.min_relief)")
    return floor


def _logger(tracker):
    if tracker.run_id is None:
        return False
    from pytorch_lightning.loggers import MLFlowLogger

    logger = MLFlowLogger(tracking_uri=tracker.client.tracking_uri, run_id=tracker.run_id)
    logger._experiment_id = tracker.client.get_run(tracker.run_id).info.experiment_id
    return logger


def run(cfg: DictConfig, tracker, batch_size: int = 8, crop: int | None = None, val_fraction: float = 0.1,
        num_workers: int = 0, threads: int | None = None, init_from: str | None = None,
        early_stopping_patience: int | None = None, resume_from: str | None = None, data_source: str = "dataset",
        scene_bank: dict | None = None, select_on_images: str | None = None, select_every_n_epochs: int = 1,
        select_extraction: dict | None = None, scene_render: dict | None = None, scene_targets: dict | None = None,
        keep_epochs: bool = False, dataset_patches: int | None = None,
        patch_min_relief: float | None = None) -> dict[str, float]:  # fmt: skip
    if threads:
        torch.set_num_threads(int(threads))
    model = instantiate(cfg.model)
    # the world patches' targets from the labels' relief rule, or from `patch_min_relief` (faint craters too);
    # checked before any data is built
    floor = checked_relief(cfg.data.labels.min_relief if patch_min_relief is None else patch_min_relief)
    if data_source in ("scenes", "scenes+dataset"):  # domain-randomised local scenes (trn.detect.scenes)
        if model.head != "centernet":
            raise ValueError(f"task.data_source={data_source} trains the centernet head; model.head={model.head!r}")
        bank = scene_bank_folder(cfg, scene_bank or {})
        render, targets = (OmegaConf.to_container(d, resolve=True) if isinstance(d, DictConfig) else dict(d or {})
                           for d in (scene_render, scene_targets))  # fmt: skip
        data = SceneDataModule(bank, val_fraction, batch_size, num_workers, render=render, targets=targets)
        if data_source == "scenes+dataset":  # and the world's `train` patches, centernet targets from its catalog
            folder, _ = dataset_folder(cfg, "train")
            data = MixedDataModule(data, folder, val_fraction, min_relief=floor, max_patches=dataset_patches)
    elif data_source == "dataset":
        folder, _ = dataset_folder(cfg, "train")
        data = CraterDataModule(folder, val_fraction, batch_size, crop, num_workers, seed=0,
                                center_target=model.hparams.get("center_target", "disk"))  # fmt: skip
    else:
        raise ValueError(f"task.data_source={data_source!r}: expected 'dataset', 'scenes' or 'scenes+dataset'")
    if init_from:  # fine-tune: start from a detector's weights (same architecture), e.g. full-size images last
        start_from = load_detector(init_from)
        if dict(start_from.hparams)["encoder"] != model.hparams.encoder:
            raise ValueError(f"task.init_from={init_from}: encoder {start_from.hparams['encoder']!r} is not "
                             f"model.encoder={model.hparams.encoder!r}")  # fmt: skip
        model.load_weights_from(start_from)
    out = job_dir()
    # best.ckpt by validation loss; last.ckpt after every epoch, for `task.resume_from` after an interruption
    callbacks = []
    monitor, mode = "val_loss", "min"
    if select_on_images:  # model selection on labelled images (scored, never trained on)
        callbacks.append(LabelledImageScore(select_on_images, select_every_n_epochs, extraction=select_extraction))
        monitor, mode = "real_f1", "max"
    best = ModelCheckpoint(dirpath=out / "checkpoints", filename="best", monitor=monitor, mode=mode, save_top_k=1,
                           save_last=True)  # fmt: skip
    ckpt_path = None
    if resume_from:
        ckpt_path = Path(resume_from)
        if ckpt_path.is_dir():  # a previous run's folder
            ckpt_path = ckpt_path / "checkpoints" / "last.ckpt"
        if not ckpt_path.is_file():
            raise FileNotFoundError(f"task.resume_from={resume_from}: no checkpoint at {ckpt_path}")
        log.info("resuming training from %s", ckpt_path)
    callbacks.append(best)
    if keep_epochs:  # every epoch's weights, to score each on other data than the one selection uses
        callbacks.append(ModelCheckpoint(dirpath=out / "checkpoints", filename="epoch{epoch:03d}", save_top_k=-1,
                                         save_weights_only=True, auto_insert_metric_name=False))  # fmt: skip
    if early_stopping_patience:
        from pytorch_lightning.callbacks import EarlyStopping

        callbacks.append(EarlyStopping(monitor="val_loss", mode="min", patience=int(early_stopping_patience)))
    trainer = instantiate(cfg.trainer, callbacks=callbacks, logger=_logger(tracker), default_root_dir=str(out))
    start = time.perf_counter()
    trainer.fit(model, data, ckpt_path=str(ckpt_path) if ckpt_path else None)
    seconds = time.perf_counter() - start
    n_train = len(data.train_set)
    metrics = {k: float(v) for k, v in trainer.callback_metrics.items() if v.numel() == 1}
    best_score = float(best.best_model_score) if best.best_model_score is not None else float("nan")
    metrics.update(
        {
            "train_seconds": seconds,
            "train_images_per_s": trainer.global_step * batch_size / seconds,
            "epochs": float(trainer.current_epoch),
            "train_images": float(n_train),
            f"best_{monitor}": best_score,  # the score the best checkpoint was chosen on (val_loss or real_f1)
        }
    )
    if best.best_model_path:
        exported = export_detector(load_detector(best.best_model_path), out / "detector.ckpt")
        tracker.set_tags({"detector.checkpoint": str(exported)})
        tracker.log_artifact(exported)
        print(f"best checkpoint: {best.best_model_path} ({monitor} {best_score:.4f}) -> {exported}")
    return metrics
