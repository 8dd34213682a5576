"""A results journal: one JSON line per finished task, so an interrupted run resumes where it stopped.

The file starts with a header line naming the run (``label``, the number of tasks and a SHA-256 of the tasks' canonical
JSON); every later line is ``{"i": index, "result": ...}`` for one finished task, written and flushed (``fsync``) as
soon as the task ends.  A line cut short by a crash is dropped when the journal is reopened.  Reopening a journal of a
different task list is refused: its results would not belong to these tasks.

Results pass through JSON both when they are written and when they are read back, so a resumed run returns exactly the
values a run from scratch returns (tuples become lists, ``NaN`` and infinities survive)."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Sequence

from walker_mj.exceptions import WalkerError

VERSION = 1
"""Format version written in the header."""


def tasks_digest(tasks: Sequence[dict]) -> str:
    """SHA-256 of the tasks' canonical JSON (raises ValueError for tasks that are not JSON-able)."""
    try:
        text = json.dumps(list(tasks), sort_keys=True, allow_nan=True)
    except TypeError as exc:
        raise ValueError(f"tasks: a journal needs JSON-able task arguments ({exc})") from None
    return hashlib.sha256(text.encode()).hexdigest()


def roundtrip(result: Any) -> Any:
    """``result`` as it reads back from the journal (raises ValueError if it is not JSON-able)."""
    try:
        return json.loads(json.dumps(result, allow_nan=True))
    except TypeError as exc:
        raise ValueError(f"a journaled task must return JSON-able results ({exc})") from None


class Journal:
    """The append-only results file of one task list.

    Args:
        path: The journal file (created with its folder if missing).
        tasks: The task list it belongs to.
        label: The run's name, written in the header.
        resume: Reuse the results of an existing journal of the same tasks; without it an
            existing journal is refused (pass ``resume=True`` or remove it).
    """

    def __init__(self, path: str | Path, tasks: Sequence[dict], label: str, resume: bool) -> None:
        self.path = Path(path)
        self.header = {"journal": VERSION, "label": label, "n_tasks": len(tasks), "tasks_sha256": tasks_digest(tasks)}
        self.done: dict[int, Any] = {}
        self.created: list[Path] = []  # what this object made (the file, and folders it needed)
        if self.path.exists():
            if not resume:
                raise WalkerError(f"'{self.path}' holds an unfinished run: resume it or remove the file first")
            self._load()
        else:
            folder = self.path.parent
            while not folder.exists():
                self.created.insert(0, folder)
                folder = folder.parent
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._append(self.header)
            self.created.append(self.path)

    def _load(self) -> None:
        raw = self.path.read_bytes()
        lines = raw.split(b"\n")
        good = len(raw) - len(lines[-1])  # bytes up to the last newline: a torn last line is dropped
        try:
            head = json.loads(lines[0]) if lines[0] else None
        except ValueError:
            head = None
        if head != self.header:
            raise WalkerError(
                f"'{self.path}' is the journal of a different run "
                f"({(head or {}).get('label', 'unreadable header')}): remove it to start over"
            )
        for line in lines[1:-1]:
            try:
                rec = json.loads(line)
                i = int(rec["i"])
            except (ValueError, KeyError, TypeError):
                raise WalkerError(f"'{self.path}' has a corrupt line: remove it to start over") from None
            if not 0 <= i < self.header["n_tasks"]:
                raise WalkerError(f"'{self.path}' names task {i} of {self.header['n_tasks']}")
            self.done[i] = rec["result"]
        if good < len(raw):
            with open(self.path, "r+b") as f:
                f.truncate(good)

    def _append(self, record: dict) -> None:
        line = json.dumps(record, allow_nan=True) + "\n"
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())

    def record(self, i: int, result: Any) -> Any:
        """Write task ``i``'s result; returns it as read back (see :func:`roundtrip`)."""
        value = roundtrip(result)
        self._append({"i": int(i), "result": value})
        self.done[int(i)] = value
        return value

    def discard_if_empty(self) -> None:
        """A journal this run created that holds no result (a refused or failed start) is removed, with
        the folders made for it if they are empty: there is nothing to resume, and a header-only
        journal would refuse the next plain run."""
        if self.done or self.path not in self.created:
            return
        self.path.unlink(missing_ok=True)
        for folder in reversed(self.created[:-1]):
            try:
                folder.rmdir()
            except OSError:
                break
