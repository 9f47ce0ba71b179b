"""Running a study: the folder's record (``study.json``), its sessions, and the run.

A study is model + scene + protocol + Γ list + openings (:class:`StudySpec`), cut into
units (:mod:`granjam.study.units`) run by an executor (:mod:`granjam.study.executors`)
and read back by :func:`granjam.load` (:mod:`granjam.study.results`). The results are
bit-identical to an uninterrupted run, and to
``granjam.jamming(ensemble=granjam.steady_state(...))`` with the same values.
"""

from __future__ import annotations

import datetime as _dt
import json
import platform
import socket
import sys
from pathlib import Path
from typing import Any

from .._build import provenance
from ..progress import progress_bar, show_progress
from ..threads import get_num_threads, threads_for
from .executors import run_dask, run_local
from .lock import FolderLock
from .manifest import MANIFEST, read_records
from .results import Study, load
from .spec import StudySpec
from .storage import TMP_SUFFIX, StudyFileError, atomic_write
from .units import pending

__all__ = ["Study", "load", "run_study"]


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _open_folder(folder: Path, spec: StudySpec, session: dict[str, Any]) -> dict[str, Any]:
    """Create the study's folder, or check that it holds this very study; record the session."""
    path = folder / "study.json"
    if path.exists():
        try:
            record = json.loads(path.read_text())
            other = StudySpec.from_dict(record["spec"])
            if not isinstance(record.get("sessions"), list):
                raise TypeError("its sessions are not a list")
        except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
            raise StudyFileError(f"{path}: not a granjam study record ({type(exc).__name__}: {exc})") from None
        if other.key != spec.key:
            diff = "; ".join(spec.differences(other)) or "(same fields, other key)"
            raise ValueError(
                f"{folder} holds a study with other parameters ({diff}); use another folder, or rerun with its parameters"
            )
        if not (folder / MANIFEST).is_dir():
            raise StudyFileError(
                f"{folder}: a study written before manifests (granjam 0.1), whose files cannot be checked; "
                "read it with granjam.load, and run the study in a new folder"
            )
    else:
        # Without study.json the folder may still hold units of some study: the manifest
        # says whose (read_records refuses records of another key, naming them).
        read_records(folder, spec.key)
        # The manifest's folder first: a study.json beside no manifest is a study of 0.1.
        (folder / MANIFEST).mkdir(exist_ok=True)
        record = {"spec": spec.to_dict(), "study_key": spec.key, "sessions": []}
    record["sessions"].append(session)
    _write_record(path, record)
    return record


def _write_record(path: Path, record: dict[str, Any]) -> None:
    text = json.dumps(record, indent=1, sort_keys=True)
    atomic_write(path, lambda tmp: tmp.write_text(text))


def run_study(
    folder: str | Path,
    spec: StudySpec,
    *,
    threads: int | None = None,
    client=None,
    threads_per_task: int = 1,
    progress: bool | None = None,
    command_line: list[str] | None = None,
) -> Study:
    """Run (or resume) the study ``spec`` in ``folder`` and return it loaded.

    Parameters
    ----------
    folder : str or Path
        The study's folder: created, or resumed if it holds this study; a folder holding
        a study with other parameters is refused, naming the differences.
    spec : StudySpec
        The study.
    threads : int, optional
        Threads of the local executor (default :func:`granjam.get_num_threads`).
    client : distributed.Client, optional
        Run the units as Dask tasks on this client's workers instead.
    threads_per_task : int
        Threads each Dask task uses (1: one task per core, no oversubscription).
    progress : bool, optional
        Show a progress bar of units done (default: when stderr is a terminal).
    command_line : list of str, optional
        Recorded in the provenance (default ``sys.argv``).
    """
    if not isinstance(spec, StudySpec):
        raise TypeError(f"spec must be a StudySpec, got {type(spec).__name__}")
    from .. import __version__

    folder = Path(folder)
    # Every input is checked before the folder is touched.
    threads = get_num_threads() if threads is None else threads_for(threads)
    threads_per_task = threads_for(threads_per_task)
    session = {
        "started": _now(), "finished": None, "host": socket.gethostname(), "platform": platform.platform(),
        "python": sys.version.split()[0], "granjam_version": __version__, **provenance(),
        "executor": "local" if client is None else f"dask {getattr(client.scheduler, 'address', client)}",
        "threads": threads if client is None else threads_per_task,
        "workers": None if client is None else len(client.scheduler_info().get("workers", {})),
        "command_line": list(sys.argv if command_line is None else command_line),
    }  # fmt: skip
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{folder} is a file, not a study folder")
    folder.mkdir(parents=True, exist_ok=True)
    with FolderLock(folder):
        record = _open_folder(folder, spec, session)
        # Only granjam's own temporary files, left by a killed run (the lock says no other
        # run is writing): never a user's .tmp files.
        for stale in folder.rglob(f".*{TMP_SUFFIX}"):
            stale.unlink(missing_ok=True)
        todo = pending(folder, spec)
        with progress_bar(spec.units(), "unit", f"study {folder.name}", show_progress(progress)) as bar:
            bar.update(spec.units() - sum(n for _, n in todo))
            if client is None:
                run_local(folder, spec, threads, bar)
            else:
                run_dask(folder, spec, client, threads_per_task, bar)
        session["finished"] = _now()
        record["sessions"][-1] = session
        _write_record(folder / "study.json", record)
    return load(folder)
