"""The one file writer: every file ggfit writes goes to a temporary name beside it, then is renamed.

A reader never sees half a file; the new file gets the mode `open()` would give (0666 less the
umask; `mkstemp` alone makes 0600); a path that exists and is not a regular file (a directory, a
device, a FIFO, a symbolic link) is refused before anything is written; `check_output` lets a
command refuse a bad output before it starts its work. A signal (SIGINT, SIGTERM) received before a
file's rename, even one a library swallowed, stops the write: nothing is created or replaced after it.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

from ggfit.support.errors import GGFitError
from ggfit.support.runtime import check_interrupted, deferred


def _file_mode() -> int:
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def _check_target(path: Path, label: str = "") -> None:
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if not stat.S_ISREG(mode):
        raise GGFitError(f"{label or path}: cannot write: exists and is not a regular file (a link, a device, a FIFO?)")


def same_file(a, b) -> bool:
    """Whether two paths name one file (where one is missing: whether they resolve to one path)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return Path(a).resolve() == Path(b).resolve()


def check_output(path, option: str, inputs=()) -> None:
    """Refuse, before any work, an output whose folder is missing, that is not a regular file or is an input."""
    path = Path(path)
    if not path.parent.is_dir():
        raise GGFitError(f"{option} {path}: folder does not exist")
    _check_target(path, f"{option} {path}")
    for source in inputs:
        if same_file(path, source):
            raise GGFitError(f"{option} {path}: would overwrite the input {source}; choose another name")


def write_files(folder, files: dict) -> None:
    """Write each name -> writer(path) to a temporary name in folder, then rename them all.

    If anything fails, the temporaries are removed, and so is folder if this call created it.
    """
    folder = Path(folder)
    for name in files:
        _check_target(folder / name)
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    temps = {}
    mode = _file_mode()
    try:
        for name, writer in files.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder)
            os.close(fd)
            temps[name] = Path(tmp)
            writer(temps[name])
            os.chmod(tmp, mode)
        with deferred():  # a signal recorded before a rename stops it (and during one, is raised after)
            for name, tmp in temps.items():
                check_interrupted()
                os.replace(tmp, folder / name)
    except BaseException:
        for tmp in temps.values():
            tmp.unlink(missing_ok=True)
        if created:
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise


def write_file(path, writer) -> None:
    """One file, written by writer(temporary path)."""
    path = Path(path)
    write_files(path.parent if str(path.parent) else Path("."), {path.name: writer})


def write_text(path, text: str) -> None:
    """One UTF-8 text file."""
    write_file(path, lambda p: p.write_text(text, encoding="utf-8"))
