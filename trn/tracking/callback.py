"""Hydra callback: the parent MLflow run of a multirun, opened before any job and closed after all."""

from __future__ import annotations

import atexit
import logging
from typing import Any

from hydra.experimental.callback import Callback
from hydra.utils import instantiate
from omegaconf import DictConfig

from trn.tracking.base import raise_on_sigterm, terminated

log = logging.getLogger(__name__)


class MlflowSweepCallback(Callback):
    def __init__(self) -> None:
        self._tracking = None
        self._config: DictConfig | None = None

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        tracking = instantiate(config.logger)
        tracking.start_sweep(config)
        self._tracking, self._config = tracking, config
        raise_on_sigterm()  # a SIGTERM of the launching process unwinds, so the parent is closed as KILLED
        # Hydra skips on_multirun_end when a job fails; close the parent on the way out regardless.
        atexit.register(self._close)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        self._close()

    def _close(self) -> None:
        if self._tracking is None:
            return
        tracking, config, self._tracking = self._tracking, self._config, None
        atexit.unregister(self._close)
        try:
            tracking.end_sweep(config, killed=terminated())
        except Exception as exc:
            log.warning("could not close the sweep's parent MLflow run: %s", exc)
