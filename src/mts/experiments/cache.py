"""Content-addressed cache folders for datasets and trained models.

An entry is `<root>/<kind>/<key>/`, where the key is a fingerprint of every value that affects
the content. It is built in `<root>/<kind>/.<key>.partial/` (which may hold resumable work) and
renamed into place only when complete, so a folder under its final name is always whole. An
exclusive file lock per key makes concurrent builders of the same key wait for each other; the
second then finds the entry complete and reuses it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import hashlib
import json
import os
import shutil
from pathlib import Path
from typing import Any, Iterator


def fingerprint(payload: Any) -> str:
    """A stable 16-hex-digit digest of JSON-able data (dataclasses are taken field by field)."""
    def plain(value: Any) -> Any:
        if dataclasses.is_dataclass(value):
            return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if isinstance(value, dict):
            return {str(k): plain(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        return value

    text = json.dumps(plain(payload), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class CacheEntry:
    def __init__(self, root: Path, kind: str, key: str) -> None:
        self.key = key
        self.folder = Path(root) / kind
        self.final = self.folder / key
        self.partial = self.folder / f".{key}.partial"
        self._lock_path = self.folder / f".{key}.lock"

    def is_complete(self) -> bool:
        return self.final.is_dir()

    @contextlib.contextmanager
    def locked(self) -> Iterator["CacheEntry"]:
        """Hold the key's exclusive lock (blocks while another process builds the same key)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        with open(self._lock_path, "a") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX)
            try:
                yield self
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)

    def start(self) -> Path:
        """The partial folder, kept from an interrupted build so that work can resume."""
        self.partial.mkdir(parents=True, exist_ok=True)
        return self.partial

    def publish(self) -> Path:
        """Move the finished partial folder to its final name in one rename."""
        os.replace(self.partial, self.final)
        return self.final

    def discard_partial(self) -> None:
        shutil.rmtree(self.partial, ignore_errors=True)
