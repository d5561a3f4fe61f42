"""Whole-or-nothing file writes into caches that several processes may fill at once."""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path


def scratch_path(path: str | Path) -> Path:
    """A sibling of `path` to write into and then `replace` onto it, unique to this writer.

    Two jobs of a sweep can build the same cache entry at the same moment (a world's catalog, a truth's
    detections); with a shared `.tmp` name one job's `replace` takes the other's half-written file away and
    the second `replace` fails with FileNotFoundError. The suffix is kept last so GDAL still knows the format.
    """
    path = Path(path)
    return path.with_name(f"{path.stem}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp{path.suffix}")


@contextlib.contextmanager
def atomic_write(path: str | Path) -> Iterator[Path]:
    """`with atomic_write(path) as tmp:` write `tmp` (a `scratch_path`); on leaving, it replaces `path` whole.
    A write that fails leaves `path` as it was and removes its scratch file."""
    tmp = scratch_path(path)
    try:
        yield tmp
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
