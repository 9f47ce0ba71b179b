"""One writer per study folder: a lock file taken for the run.

``.granjam.lock`` is created exclusively (``O_CREAT | O_EXCL``) and holds who took it:
host, pid and start time. A second run on the folder is refused at once, naming the
holder. A lock left by a killed run on this host (its pid no longer alive) is stale and
taken over; a lock held from another host cannot be checked from here and is refused with
what it says, so that a user who knows that run is gone can remove the file.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import socket
from pathlib import Path

from .storage import StudyFileError

__all__ = ["LOCK", "FolderLock", "StudyLockedError"]

LOCK = ".granjam.lock"


class StudyLockedError(StudyFileError):
    """The folder is being written by another run (the message names it)."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


class FolderLock:
    """The lock of one study folder, held while the context is open."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / LOCK
        self.holder = {
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "started": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        }

    def _create(self) -> bool:
        try:
            fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        except FileExistsError:
            return False
        with os.fdopen(fd, "w") as f:
            json.dump(self.holder, f)
        return True

    def _read(self) -> dict | None:
        try:
            return json.loads(self.path.read_text())
        except FileNotFoundError:
            return None
        except (OSError, ValueError):
            return {}

    def _stale(self, other: dict) -> bool:
        """Whether a lock read from the file was left by a killed run on this host."""
        pid = other.get("pid")
        return other.get("host") == self.holder["host"] and isinstance(pid, int) and not _alive(pid)

    def check(self) -> None:
        """Raise :class:`StudyLockedError` if another live run holds the lock now (a
        check before the work; :meth:`acquire` is the one that counts). A lock this
        process holds is not another run's."""
        other = self._read()
        ours = other is not None and (other.get("host"), other.get("pid")) == (self.holder["host"], os.getpid())
        if other is not None and not ours and not self._stale(other):
            raise self._held(other)

    def _held(self, other: dict) -> StudyLockedError:
        return StudyLockedError(
            f"{self.path.parent}: another run is writing this study (host {other.get('host')!r}, pid "
            f"{other.get('pid')!r}, since {other.get('started', '?')}); wait for it, or remove {self.path} if that run is gone"
        )

    def acquire(self) -> None:
        for _ in range(3):
            if self._create():
                return
            other = self._read()
            if other is None:  # released meanwhile
                continue
            if self._stale(other):
                # A killed run's lock: take it over. Renaming it away first means only one
                # of two runs taking over at once can succeed at the create.
                stale = self.path.with_name(f"{LOCK}.stale.{os.getpid()}")
                try:
                    os.replace(self.path, stale)
                    stale.unlink()
                except FileNotFoundError:
                    pass
                continue
            raise self._held(other)
        raise StudyLockedError(f"{self.path}: could not take the lock (another run keeps taking it)")

    def release(self) -> None:
        if self._read() == self.holder:
            self.path.unlink(missing_ok=True)

    def __enter__(self) -> FolderLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()
