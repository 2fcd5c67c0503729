"""The one way the project writes a file: to a temporary name beside it, then a rename, so that a
killed job never leaves half a file where a whole one is expected."""
from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def write(path) -> Iterator[Path]:
    """Yield the temporary path to write; on success it replaces `path`, on an error it goes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
