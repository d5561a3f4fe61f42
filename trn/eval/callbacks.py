"""Lightning callbacks that score a model while it trains (scoring only: no gradient step sees the images)."""

from __future__ import annotations

import logging
from pathlib import Path

import pytorch_lightning as pl

log = logging.getLogger(__name__)


class _ModelAsDetector:
    """The LightningModule behind the detector interface (`.detect(tiles)`), for scoring during training."""

    def __init__(self, model, extraction: dict):
        self.model, self.extraction = model, extraction

    def detect(self, images, truths=None, keys=None):
        return self.model.detect(list(images), batch_size=16, **self.extraction)


class LabelledImageScore(pl.Callback):
    """Every `every_n_epochs`, score the model on a folder of labelled images (`trn.eval.labelled`) and log
    `real_f1`, `real_precision`, `real_recall` (and per radius bin), e.g. for model selection on a
    development set. Scoring only: no gradient step ever sees these images."""

    def __init__(self, folder: str | Path, every_n_epochs: int = 1, scale: float = 1.0,
                 extraction: dict | None = None, **score_kwargs):  # fmt: skip
        self.folder, self.every, self.scale = Path(folder), max(1, int(every_n_epochs)), float(scale)
        self.extraction, self.score_kwargs = dict(extraction or {}), score_kwargs
        if not self.folder.is_dir():
            raise FileNotFoundError(f"task.select_on_images={self.folder}: no such folder of labelled images")

    def on_validation_epoch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        if trainer.sanity_checking or (trainer.current_epoch + 1) % self.every:
            return
        from trn.eval.labelled import score_folder

        was_training = pl_module.training
        m, *_ = score_folder(_ModelAsDetector(pl_module, self.extraction), self.folder, self.scale,
                             **self.score_kwargs)  # fmt: skip
        if was_training:
            pl_module.train()
        keys = ["f1", "precision", "recall", "f1_r6-10", "f1_r10-20", "f1_r20-60", "recall_r6-10", "recall_r10-20",
                "recall_r20-60", "challenge_score"]  # fmt: skip
        pl_module.log_dict({f"real_{k.replace('-', '_')}": float(m[k]) for k in keys if k in m}, on_epoch=True)
        log.info("epoch %d on %s: F1 %.3f (P %.3f, R %.3f)", trainer.current_epoch, self.folder.name, m["f1"],
                 m["precision"], m["recall"])  # fmt: skip
