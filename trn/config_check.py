"""Type-check config groups against the signatures of what they build, before anything runs.

Every `_target_` in trn is an annotated function or class, so its signature *is* the schema: a key it
does not take, or a value of the wrong type (`task.n_trials=abc`), is refused with the key's full name
and what was expected -- at start-up, not an hour into a run.
"""

from __future__ import annotations

import inspect
import types
import typing
from collections.abc import Mapping, Sequence

from hydra.utils import get_object
from omegaconf import DictConfig, ListConfig, OmegaConf

GROUPS = ("task", "camera", "detector", "measurement", "matcher", "filter")

# What a config may build. A config from outside the repo (a colleague's experiment file, `--config-dir`,
# `hydra.searchpath`) could otherwise name any callable -- `os.system` included. Extend with the
# environment variable TRN_ALLOW_TARGETS="mypkg.,otherpkg.module." (comma-separated prefixes).
ALLOWED_TARGETS = ("trn.", "pytorch_lightning.", "lightning.", "torch.", "segmentation_models_pytorch.",
                   "albumentations.")  # fmt: skip


class ConfigTypeError(TypeError):
    pass


def _accepts(value, hint) -> bool:
    if hint is typing.Any or hint is inspect.Parameter.empty:
        return True
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return any(_accepts(value, h) for h in typing.get_args(hint))
    if hint is type(None):
        return value is None
    if hint is bool:
        return isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if hint is str:
        return isinstance(value, str)
    target = origin or hint
    if target in (dict, Mapping) or (isinstance(target, type) and issubclass(target, Mapping)):
        return isinstance(value, dict | DictConfig)
    if target in (list, tuple, Sequence) or (isinstance(target, type) and issubclass(target, list | tuple)):
        return isinstance(value, list | tuple | ListConfig)
    return True  # anything richer (paths, arrays, objects): not checked here


def check_node(node: DictConfig, path: str) -> None:
    """Raise ConfigTypeError if `node`'s keys do not fit the signature of its `_target_`."""
    target = node.get("_target_") if isinstance(node, DictConfig) else None
    if target is None:
        return
    obj = get_object(target)
    func = obj.__init__ if inspect.isclass(obj) else obj
    sig = inspect.signature(func)
    try:
        hints = typing.get_type_hints(func)
    except Exception:  # unresolvable annotations: check the keys only
        hints = {}
    takes_any = any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())
    for key in node:
        if str(key).startswith("_"):
            continue
        if key not in sig.parameters:
            if takes_any:
                continue
            options = sorted(k for k in sig.parameters if k not in ("self", "cfg", "tracker"))
            raise ConfigTypeError(f"{path}.{key}: not a setting of {target} (it takes: {', '.join(options)})")
        value = OmegaConf.select(node, str(key), throw_on_resolution_failure=False)
        value = OmegaConf.to_container(value, resolve=True) if OmegaConf.is_config(value) else value
        hint = hints.get(key, sig.parameters[key].annotation)
        if not _accepts(value, hint):
            want = getattr(hint, "__name__", str(hint)).replace("typing.", "")
            raise ConfigTypeError(f"{path}.{key}={value!r}: expected {want} (for {target})")


def allowed_prefixes() -> tuple[str, ...]:
    import os

    extra = tuple(p.strip() for p in os.environ.get("TRN_ALLOW_TARGETS", "").split(",") if p.strip())
    return ALLOWED_TARGETS + extra


def check_targets(node, path: str = "", allowed: tuple[str, ...] | None = None) -> None:
    """Every `_target_` in the job's config must come from an allowed package."""
    allowed = allowed or allowed_prefixes()
    if isinstance(node, DictConfig):
        target = node._get_node("_target_") if "_target_" in node else None
        if target is not None:
            value = str(target._value())
            if not value.startswith(allowed):
                raise ConfigTypeError(f"{path or '<root>'}._target_={value!r}: not an allowed target (allowed: "
                                      f"{', '.join(allowed)}; extend with TRN_ALLOW_TARGETS)")  # fmt: skip
        for key in node:
            if key != "hydra":
                check_targets(node._get_node(key), f"{path}.{key}" if path else str(key), allowed)
    elif isinstance(node, ListConfig):
        for i in range(len(node)):
            check_targets(node._get_node(i), f"{path}[{i}]", allowed)


def check_config(cfg: DictConfig) -> None:
    check_targets(cfg)
    for group in GROUPS:
        if group in cfg and isinstance(cfg[group], DictConfig):
            check_node(cfg[group], group)
