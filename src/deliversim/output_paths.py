"""Output paths checked before any work: a run folder or an output file that cannot be
written is a UsageError (one line, exit 2), raised before a solve and writing nothing."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from deliversim.cli_errors import UsageError


def _nearest_existing(p: Path) -> Path:
    """p, or its nearest ancestor that exists."""
    p = p.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _cannot_write(folder: Path) -> str | None:
    """Why a file cannot be made in folder (None: it can), by making and removing a probe."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".deliversim-probe-", dir=folder))
    except OSError as e:
        return e.strerror or type(e).__name__
    return None


def _check_can_create_in(path: Path, option: str, shown: Path) -> None:
    """path's nearest existing ancestor is a folder we can write into."""
    base = _nearest_existing(path)
    if not base.is_dir():
        raise UsageError(f"{option} {shown}: {base} is a file, so no folder can be made there; give a writable folder")
    why = _cannot_write(base)
    if why is not None:
        raise UsageError(f"{option} {shown}: cannot write in {base} ({why}); give a writable folder")


def check_out_dir(out: str | Path, option: str = "--out") -> None:
    """out can be the run folder: an existing folder we can write in (and beside: the run is
    written next to it first), or a missing one that can be created."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{option} {out} is a file; give a folder (it is created if missing)")
    if out.is_dir():
        why = _cannot_write(out)
        if why is not None:
            raise UsageError(f"{option} {out}: cannot write in it ({why}); give a writable folder")
    _check_can_create_in(out.parent, option, out)


def check_out_file(path: str | Path, option: str, suffix: str) -> None:
    """path can be an output file ending in suffix: not a folder, its folder creatable."""
    p = Path(path)
    if not str(p).endswith(suffix):
        raise UsageError(f"{option} {p}: the file must end in {suffix}")
    if p.is_dir():
        raise UsageError(f"{option} {p} is a folder; give a file name ending in {suffix}")
    _check_can_create_in(p.parent, option, p)
