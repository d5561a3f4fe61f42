"""Content-addressed cache under outputs/cache/: a thing built from a config lives in a folder named by
the hash of that config, is built into a temporary folder and renamed into place only when complete,
so an interrupted build never looks like a result and a changed config never reuses a stale one."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

#: Bump when the on-disk format or the generating code changes meaningfully.
CACHE_VERSION = 1


def config_hash(tree: Any, length: int = 12) -> str:
    if isinstance(tree, DictConfig):
        tree = OmegaConf.to_container(tree, resolve=True)
    blob = json.dumps({"v": CACHE_VERSION, "cfg": tree}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:length]


def file_digest(path: str | Path, length: int = 16) -> str:
    """Content hash of a file (e.g. a checkpoint): results made with it are keyed by its bytes, not its name.
    Remembered per (path, size, modification time): a Monte Carlo keys each of its 50 truths by the same
    8 MB of detector files."""
    st = os.stat(path)
    memo = (str(Path(path).resolve()), st.st_size, st.st_mtime_ns)
    if memo not in _DIGESTS:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        _DIGESTS[memo] = h.hexdigest()
    return _DIGESTS[memo][:length]


_DIGESTS: dict[tuple, str] = {}


def cached_folder(root: str | Path, name: str, tree: Any, build: Callable[[Path], None]) -> tuple[Path, bool]:
    """The folder for (name, config); built by `build(tmp_folder)` if absent. Returns (folder, was_cached).
    Jobs wanting the same folder at once (a sweep's shards on a fresh cache) build it once: the others wait on
    its lock and then read it. They used to share one '.partial' folder and write over each other's files."""
    final = Path(root) / f"{name}-{config_hash(tree)}"
    if (final / ".complete").is_file():
        return final, True
    final.parent.mkdir(parents=True, exist_ok=True)
    lock = final.with_name(final.name + ".lock")
    with _build_lock(lock):
        if (final / ".complete").is_file():  # another job built it while this one waited
            return final, True
        for stale in final.parent.glob(final.name + ".partial*"):  # left by a job that died: none runs now
            shutil.rmtree(stale, ignore_errors=True)
        tmp = final.with_name(f"{final.name}.partial-{os.getpid()}")
        tmp.mkdir(parents=True)
        build(tmp)
        plain = OmegaConf.to_container(tree, resolve=True) if isinstance(tree, DictConfig) else tree
        (tmp / "config.json").write_text(json.dumps(plain, indent=2, default=str))
        (tmp / ".complete").write_text(config_hash(tree) + "\n")
        shutil.rmtree(final, ignore_errors=True)  # an incomplete leftover
        tmp.rename(final)
        # no lock file left beside the folders: a job that waits on it sees '.complete' once it holds it, and
        # one arriving later sees '.complete' before it looks for a lock
        lock.unlink(missing_ok=True)
    return final, False


@contextmanager
def _build_lock(path: Path):
    """An exclusive lock on `path` for as long as the block runs (released if the process dies). Where the
    platform has no fcntl (Windows) there is none: each job then builds into its own scratch folder."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on the reference machines
        yield
        return
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
