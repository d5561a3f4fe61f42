"""``task=info``: the composed config in brief, library versions, and an environment check."""

from __future__ import annotations

import importlib
import importlib.metadata
import logging
import os
import platform
import time
from collections.abc import Sequence
from typing import Any

from omegaconf import DictConfig, OmegaConf

import trn

log = logging.getLogger(__name__)

# Distribution names whose versions a bug report needs.
DISTRIBUTIONS = [
    "torch",
    "torchvision",
    "pytorch-lightning",
    "segmentation-models-pytorch",
    "albumentations",
    "opencv-python-headless",
    "numpy",
    "scipy",
    "pandas",
    "pyarrow",
    "rasterio",
    "pyproj",
    "matplotlib",
    "hydra-core",
    "omegaconf",
    "mlflow",
]


def versions() -> dict[str, str]:
    out = {"trn": trn.__version__, "python": platform.python_version()}
    for dist in DISTRIBUTIONS:
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def check_imports(modules: Sequence[str]) -> dict[str, float]:
    """Import each module; seconds per import. Raises naming every module that failed."""
    seconds, failures = {}, []
    for name in modules:
        start = time.perf_counter()
        try:
            importlib.import_module(name)
        except Exception as exc:  # ImportError, or a broken binary raising something else
            failures.append(f"{name} ({type(exc).__name__}: {exc})")
            continue
        seconds[name] = time.perf_counter() - start
    if failures:
        raise ModuleNotFoundError(
            "task.require lists modules that do not import: " + "; ".join(failures) + " -- run `make install`"
        )
    return seconds


def config_summary(cfg: DictConfig) -> dict[str, Any]:
    from trn.config import hydra_config

    summary: dict[str, Any] = {"name": cfg.name, "output_dir": cfg.paths.output_dir}
    hc = hydra_config()
    if hc is not None:
        summary["job_dir"] = hc.runtime.output_dir
        summary["choices"] = {k: v for k, v in hc.runtime.choices.items() if not str(k).startswith("hydra/")}
        summary["launcher"] = hc.runtime.choices.get("hydra/launcher")
        summary["overrides"] = list(hc.overrides.task)
    summary["tracking_uri"] = os.environ.get("MLFLOW_TRACKING_URI") or cfg.logger.get("tracking_uri", "none")
    return summary


def run(cfg: DictConfig, tracker, require: Sequence[str] = (), require_cuda: bool = False) -> dict[str, float]:
    summary = config_summary(cfg)
    vers = versions()
    import_seconds = check_imports(list(require))

    import torch

    cuda = torch.cuda.is_available()
    if require_cuda and not cuda:
        raise RuntimeError("task.require_cuda=true but torch sees no CUDA device on this machine")

    lines = ["", "trn info", "--------"]
    lines += [f"  {k:<12} {v}" for k, v in summary.items() if k != "choices"]
    lines += [f"  {'choices':<12} " + ", ".join(f"{k}={v}" for k, v in summary.get("choices", {}).items())]
    lines += ["", "  versions"]
    lines += [f"    {k:<30} {v}" for k, v in vers.items()]
    device = torch.cuda.get_device_name(0) if cuda else "cpu"
    lines += ["", f"  device       {device} (torch threads {torch.get_num_threads()}, cpus {os.cpu_count()})"]
    if import_seconds:
        lines += [
            "",
            "  required modules import: " + ", ".join(f"{k} {v:.2f}s" for k, v in import_seconds.items()),
        ]
    print("\n".join(lines), flush=True)
    log.info("config:\n%s", OmegaConf.to_yaml(cfg, resolve=True))
    tracker.set_tags({f"version.{k}": v for k, v in vers.items()})

    return {
        "cuda_available": float(cuda),
        "cuda_devices": float(torch.cuda.device_count()),
        "cpu_count": float(os.cpu_count() or 0),
        "torch_threads": float(torch.get_num_threads()),
        "modules_checked": float(len(import_seconds)),
        "import_seconds_total": float(sum(import_seconds.values())),
    }
