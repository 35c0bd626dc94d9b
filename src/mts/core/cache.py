"""Content-addressed cache entries for datasets and trained models.

An entry is `<root>/<kind>/<key>/`, the key a fingerprint of every value that affects the
content, the entry format version included (an entry of an older format has another key, so
it is rebuilt, never reused). It is built in `.<key>.partial/`, with resumable work in
`.<key>.work/`, and renamed into place only when complete (the work folder and the lock file
are then removed), with `manifest.json` listing every
file with its size and SHA-256. A published entry is never written to again. Using an entry
checks it against its manifest: a missing, truncated or edited file is a `CacheDamaged` error
naming the file and how to rebuild it, never a silently different result. An exclusive file
lock per key makes concurrent builders of one key wait; the second finds the entry complete.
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

from mts.core.errors import CacheDamaged
from mts.core.files import write_text

MANIFEST = "manifest.json"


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


def file_digest(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _listing(folder: Path) -> dict[str, dict]:
    return {str(p.relative_to(folder)): {"size": p.stat().st_size, "sha256": file_digest(p)}
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name != MANIFEST}


def folder_digest(folder: Path) -> str:
    """A digest of every file's name, size and content under `folder`."""
    return fingerprint(_listing(folder))


class CacheEntry:
    def __init__(self, root: Path, kind: str, key: str, rebuild: str) -> None:
        """`rebuild`: the command that builds this entry, quoted in the damage report."""
        self.key, self.kind, self.rebuild = key, kind, rebuild
        self.folder = Path(root) / kind
        self.final = self.folder / key
        self.partial = self.folder / f".{key}.partial"
        self.work = self.folder / f".{key}.work"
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

    def start(self) -> tuple[Path, Path]:
        """(the partial folder, the work folder), both kept from an interrupted build."""
        self.partial.mkdir(parents=True, exist_ok=True)
        self.work.mkdir(parents=True, exist_ok=True)
        return self.partial, self.work

    def publish(self) -> Path:
        """Write the manifest, rename the partial folder into place, drop the work folder."""
        manifest = {"kind": self.kind, "key": self.key, "files": _listing(self.partial)}
        write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n", self.partial / MANIFEST)
        os.replace(self.partial, self.final)
        self.tidy()
        return self.final

    def discard_unfinished(self) -> None:
        """After a build failed before it made anything worth resuming: the partial and work
        folders go, so that a bad input leaves nothing in the cache (the lock file stays: another
        process may be waiting on it)."""
        shutil.rmtree(self.work, ignore_errors=True)
        shutil.rmtree(self.partial, ignore_errors=True)

    def tidy(self) -> None:
        """Once the entry is complete, and under its lock: remove the work folder, any partial
        folder and the lock file, so that nothing is left beside the entry. A process still
        waiting on the removed lock file gets it next and finds the entry complete."""
        self.discard_unfinished()
        self._lock_path.unlink(missing_ok=True)

    def verify(self) -> Path:
        """The entry's folder, after checking every file against the manifest."""
        return verify_folder(self.final, f"remove the entry (rm -r {self.final}) and rerun `{self.rebuild}` "
                                         "with the same overrides to rebuild it")


def verify_folder(folder: Path, remedy: str) -> Path:
    """`folder`, after checking every file its manifest lists; CacheDamaged (ending in `remedy`)
    for a missing, truncated or edited file."""
    def damaged(name: str, problem: str) -> None:
        raise CacheDamaged(f"cache entry {folder}: {name} {problem}; {remedy}")

    try:
        listed = json.loads((folder / MANIFEST).read_text())["files"]
    except (OSError, ValueError, KeyError):
        damaged(MANIFEST, "is missing or unreadable")
    for name, expected in listed.items():
        path = folder / name
        if not path.is_file():
            damaged(name, "is missing")
        if path.stat().st_size != expected["size"]:
            damaged(name, f"has {path.stat().st_size} bytes, the manifest says {expected['size']}")
        if file_digest(path) != expected["sha256"]:
            damaged(name, "differs from the manifest (edited?)")
    return folder
