"""The output folder of a job: checked before any work, locked while in use, written
through a staging folder beside it and moved into place.

Every command that writes (``--out DIR``) goes through ``OutputFolder``:

- **checked first**: ``DIR`` must be a directory or creatable, writable, with room on its disk,
  and must not be a file or a broken link; a folder that holds anything is refused unless
  ``overwrite`` (which first removes the files an earlier job wrote, as its manifest lists them,
  and leaves the user's own) or it is the same resumable job's folder (a study's, a fit's: the
  manifest's ``job`` matches);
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
"""{"job": what wrote the folder (a resumable job's identity, or null), "files": the files the
jobs wrote into it, relative to it (what ``overwrite`` removes)}."""
RESULT_MARKERS = ("meta.json", MANIFEST)
"""A folder holding one of these holds another run's results."""
RESULT_FILES = ("results.csv", "meta.json", "summary.csv", "report.md", "params.toml")
"""Names the jobs write: a user's own file of such a name is never replaced (not even with
``overwrite``)."""
MIN_FREE_BYTES = 50 * 2**20
"""Free space a job needs where it writes (a lattice run's table, figure and VTK snapshots)."""


def check_output(path, *, overwrite: bool = False, option: str = "--out", job: dict | None = None) -> Path:
    """Raise ``ValueError`` naming ``option`` unless ``path`` can take a job's results: ``job``
    (a resumable job's identity, JSON-ready) accepts the folder that job wrote."""
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"{option} = {path!r} must be a folder's path")
    if not str(path).strip():  # Path("") is the working folder: never a folder a user meant
        raise ValueError(f"{option} = {str(path)!r} is empty; give a folder")
    if str(path).startswith("~"):  # the shell expands it unquoted; pandas would, Path does not
        raise ValueError(f"{option} = {str(path)!r} starts with '~', which was not expanded; give the full path")
    p = Path(path)
    if p.is_symlink() and not p.exists():
        raise ValueError(
            f"{option} = {str(p)!r} is a symbolic link to {os.readlink(p)!r}, which does not exist or loops; "
            "give a folder"
        )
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
    if p.is_dir() and not os.access(p.resolve().parent, os.W_OK | os.X_OK):
        # the results are staged beside the folder and moved in: its parent must take them
        raise ValueError(
            f"{option} = {str(p)!r} cannot be written: the results are staged beside it, and there is no "
            f"write permission in {str(p.resolve().parent)!r}"
        )
    disk = shutil.disk_usage(probe)
    if disk.total > 0 and disk.free < MIN_FREE_BYTES:  # total 0: a pseudo file system (/sys, /proc)
        raise ValueError(
            f"{option} = {str(p)!r}: only {disk.free / 2**20:.1f} MiB free on its disk, a run needs "
            f"{MIN_FREE_BYTES / 2**20:.0f} MiB; free some space or give a folder on another disk"
        )
    if p.is_dir() and overwrite:
        ours = set(read_manifest(p)["files"])
        clash = [n for n in RESULT_FILES if (p / n).exists() and n not in ours]
        if clash:
            raise ValueError(
                f"{option} = {str(p)!r}: --overwrite would replace {', '.join(clash)}, which cslbench did not "
                "write there; move it or give another folder"
            )
    if p.is_dir() and not overwrite:
        held = sorted(q.name for q in p.iterdir() if q.name != LOCK and ".staging-" not in q.name)
        manifest = read_manifest(p)
        if held and not (job is not None and same_job(manifest["job"], job)):
            ours = set(manifest["files"]) | {MANIFEST, "failure/"}  # failure/: an integrator's reproducer
            theirs = [n for n in held if n not in ours and not any(f.startswith(n + "/") for f in ours)]
            if manifest["job"] is not None:  # a study's, a fit's: its cache is its own
                what = f"another job's results ({manifest['job'].get('command', 'a job')}"
                if job is not None and manifest["job"].get("command") == job.get("command"):
                    differ = sorted(k for k in set(job) | set(manifest["job"]) if job.get(k) != manifest["job"].get(k))
                    what += f", with other {', '.join(differ)}"
                what += ")"
            elif theirs:
                what = f"files cslbench did not write ({', '.join(theirs[:3])}{', ...' if len(theirs) > 3 else ''})"
            else:
                what = f"another run's results ({held[0]})"
            raise ValueError(
                f"{option} = {str(p)!r} holds {what}; give a new or empty folder, or --overwrite to write "
                "into it (the files an earlier cslbench job wrote there are replaced, others kept)"
            )
    return p


def same_job(recorded, job: dict) -> bool:
    """Whether the folder's ``recorded`` job is ``job``.  A fit's folder from before its identity
    named the targets file by path (it held the file's sha256, so a new goal was another job) is
    the same fit where everything else agrees: its cache resumes rather than being cleared."""
    if recorded == job:
        return True
    if not isinstance(recorded, dict) or "targets_sha256" not in recorded or "targets" not in job:
        return False
    legacy = {k: v for k, v in job.items() if k not in ("targets", "seeds")}
    return job.get("seeds") is None and {k: v for k, v in recorded.items() if k != "targets_sha256"} == legacy


def read_manifest(folder: Path) -> dict:
    """The folder's manifest ({"job", "files"}; a list of files from before jobs were named)."""
    try:
        doc = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError):
        return {"job": None, "files": []}
    if isinstance(doc, list):
        return {"job": None, "files": [str(n) for n in doc]}
    if not isinstance(doc, dict):
        return {"job": None, "files": []}
    return {"job": doc.get("job"), "files": [str(n) for n in doc.get("files", [])]}


def write_manifest(folder: Path, files, job=None) -> None:
    """Add ``files`` to the folder's manifest; ``job`` names the job that owns it (kept if None)."""
    old = read_manifest(folder)
    doc = {"job": old["job"] if job is None else job, "files": sorted(set(old["files"]) | set(files))}
    (folder / MANIFEST).write_text(json.dumps(doc, indent=1) + "\n")


def claim(folder, *, overwrite: bool = False, option: str = "directory") -> Path:
    """Check ``folder`` before a Python job's work, as ``--out`` is checked (``check_output``),
    and with ``overwrite`` clear what earlier jobs wrote there; inside a command's own checked
    folder (``OutputFolder``) nothing is asked."""
    target = Path(folder)
    if not held_by_this_process(target):
        check_output(target, overwrite=overwrite, option=option)
        if overwrite and target.is_dir():
            clear_previous(target)
    return target


def held_by_this_process(folder: Path) -> bool:
    """True inside this process's ``OutputFolder`` for ``folder`` (it checked the folder)."""
    try:
        return int((Path(folder) / LOCK).read_text().strip() or 0) == os.getpid()
    except (OSError, ValueError):
        return False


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

    def __init__(self, path, *, overwrite: bool = False, option: str = "--out", job: dict | None = None):
        self.path = check_output(path, overwrite=overwrite, option=option, job=job)
        self.overwrite = overwrite
        self.option = option
        self.job = job
        self._locked = self._created = False

    def __enter__(self) -> OutputFolder:
        self._created = not self.path.exists()
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as err:  # e.g. a read-only file system, /sys, where access() said yes
            raise ValueError(f"{self.option} = {str(self.path)!r} cannot be created: {err.strerror}") from None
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
        if self.overwrite and (self.job is None or read_manifest(self.path)["job"] != self.job):
            clear_previous(self.path)
        if self.job is not None:  # named at once: an interrupted job's folder is resumed
            write_manifest(self.path, [], job=self.job)
        return self

    def __exit__(self, *exc) -> None:
        if self._locked:
            (self.path / LOCK).unlink(missing_ok=True)
            self._locked = False
        if self._created and self.path.is_dir():  # a job that wrote nothing leaves nothing
            left = [q.name for q in self.path.iterdir()]
            if left == [MANIFEST] and not read_manifest(self.path)["files"]:
                (self.path / MANIFEST).unlink()
                left = []
            if not left:
                self.path.rmdir()


def _reproducers(folder: Path) -> list[str]:
    """The failure reproducers an integrator wrote into ``failure/`` (``integrators.failure``:
    ``strut_<id>.json`` and ``strut_<id>_history.csv``), which no manifest lists."""
    sub = folder / "failure"
    names = list(sub.glob("strut_*.json")) + list(sub.glob("strut_*_history.csv")) if sub.is_dir() else []
    return [p.relative_to(folder).as_posix() for p in names]


def clear_previous(folder: Path) -> list[Path]:
    """Remove the files earlier jobs listed in the folder's manifest, their failure reproducers,
    the cache of the job the manifest names (a study's, a fit's: ``cache/``) and the manifest;
    any other file stays, and so do the folders that still hold one."""
    manifest = folder / MANIFEST
    removed = []
    if manifest.is_file():
        previous = read_manifest(folder)
        cache = folder / "cache"
        if previous["job"] is not None and cache.is_dir() and not cache.is_symlink():
            removed += [p.resolve() for p in cache.rglob("*") if p.is_file()]
            shutil.rmtree(cache)
        for name in previous["files"] + _reproducers(folder):
            target = (folder / name).resolve()
            if folder.resolve() in target.parents and target.is_file():
                target.unlink()
                removed.append(target)
        manifest.unlink()
    for sub in sorted({p.parent for p in removed if p.parent != folder.resolve()}, reverse=True):
        if sub.is_dir() and not any(sub.iterdir()):
            sub.rmdir()  # vtk/, failure/ once emptied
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
        folder.mkdir(parents=True, exist_ok=True)
        moved = []
        for src in sorted(p for p in stage.rglob("*") if p.is_file()):
            rel = src.relative_to(stage)
            dst = folder / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
            moved.append(rel.as_posix())
        write_manifest(folder, moved)
    finally:  # the staging folder never outlives the block, whatever failed
        shutil.rmtree(stage, ignore_errors=True)
