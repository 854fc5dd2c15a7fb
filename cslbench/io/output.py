"""The output folder of a job: checked before any work, locked while in use, written
through a staging folder beside it and moved into place.

Every command that writes (``--out DIR``) goes through ``OutputFolder``:

- **checked first**: ``DIR`` must be a directory or creatable, and writable, and must not be a
  file; a folder holding another run's results (a ``meta.json``) is refused unless
  ``overwrite``, which first removes the files that run wrote (its manifest);
- **locked**: a second job writing into the same folder is refused while the first runs
  (``.cslbench.lock`` holds the owner's process id; a lock whose process is gone is stale
  and taken over);
- **staged**: ``Result.save`` and the other writers write into a staging folder beside
  ``DIR`` and move each file into place at the end, so a crash never leaves half a result.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

LOCK = ".cslbench.lock"
MANIFEST = ".cslbench-files.json"
"""The files the last job wrote into the folder, relative to it (what ``overwrite`` removes)."""
RESULT_MARKERS = ("meta.json", MANIFEST)
"""A folder holding one of these holds another run's results."""


def check_output(path, *, overwrite: bool = False, option: str = "--out") -> Path:
    """Raise ``ValueError`` naming ``option`` unless ``path`` can take a job's results."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{option} = {str(p)!r} is an existing file, not a directory; give a folder")
    probe = p
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise ValueError(f"{option} = {str(p)!r} cannot be created: {str(probe)!r} is a file")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"{option} = {str(p)!r} cannot be written: no write permission in {str(probe)!r}")
    if p.is_dir() and not overwrite:
        held = [m for m in RESULT_MARKERS if (p / m).exists()]
        if held:
            raise ValueError(
                f"{option} = {str(p)!r} holds another run's results ({held[0]}); "
                "give a new folder, or --overwrite to replace them"
            )
    return p


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class OutputFolder:
    """A checked, locked output folder (a context manager: the lock is held inside ``with``)."""

    def __init__(self, path, *, overwrite: bool = False, option: str = "--out"):
        self.path = check_output(path, overwrite=overwrite, option=option)
        self.overwrite = overwrite
        self.option = option
        self._locked = self._created = False

    def __enter__(self) -> OutputFolder:
        self._created = not self.path.exists()
        self.path.mkdir(parents=True, exist_ok=True)
        lock = self.path / LOCK
        for _ in range(2):
            try:
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    pid = int(lock.read_text().strip() or 0)
                except (OSError, ValueError):
                    pid = 0
                if pid and pid != os.getpid() and _alive(pid):
                    raise ValueError(
                        f"{self.option} = {str(self.path)!r} is in use by another cslbench job "
                        f"(process {pid}); wait for it or give another folder"
                    ) from None
                lock.unlink(missing_ok=True)  # stale: its process is gone
                continue
            with os.fdopen(fd, "w") as f:
                f.write(str(os.getpid()))
            self._locked = True
            break
        if self.overwrite:
            clear_previous(self.path)
        return self

    def __exit__(self, *exc) -> None:
        if self._locked:
            (self.path / LOCK).unlink(missing_ok=True)
            self._locked = False
        if self._created and self.path.is_dir() and not any(self.path.iterdir()):
            self.path.rmdir()  # a job that wrote nothing leaves nothing


def clear_previous(folder: Path) -> list[Path]:
    """Remove the files the previous job listed in the folder's manifest (and the manifest)."""
    manifest = folder / MANIFEST
    removed = []
    if manifest.is_file():
        try:
            names = json.loads(manifest.read_text())
        except (OSError, ValueError):
            names = []
        for name in names:
            target = (folder / name).resolve()
            if folder.resolve() in target.parents and target.is_file():
                target.unlink()
                removed.append(target)
        manifest.unlink()
    else:  # written before manifests: the files every run writes
        for name in ("results.csv", "meta.json", "summary.csv"):
            if (folder / name).is_file():
                (folder / name).unlink()
                removed.append(folder / name)
    for sub in ("vtk", "failure"):
        if (folder / sub).is_dir():
            shutil.rmtree(folder / sub)
    return removed


@contextlib.contextmanager
def staged(folder) -> Path:
    """A staging folder beside ``folder``: what is written into it is moved into ``folder``
    when the block ends without an error, file by file (each move atomic), and the names are
    added to the folder's manifest; on an error the staging folder is removed and ``folder``
    is left as it was."""
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{folder.name}.staging-", dir=folder.parent))
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    folder.mkdir(parents=True, exist_ok=True)
    moved = []
    for src in sorted(p for p in stage.rglob("*") if p.is_file()):
        rel = src.relative_to(stage)
        dst = folder / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        os.replace(src, dst)
        moved.append(rel.as_posix())
    shutil.rmtree(stage, ignore_errors=True)
    manifest = folder / MANIFEST
    try:
        previous = json.loads(manifest.read_text()) if manifest.is_file() else []
    except (OSError, ValueError):
        previous = []
    manifest.write_text(json.dumps(sorted(set(previous) | set(moved)), indent=1) + "\n")
