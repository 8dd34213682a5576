"""Atomic, exclusive file output: write a temporary file in the same folder, then publish it.

An interrupted run never leaves a truncated result file: either the old file (or none) or the complete new one is there.
Without ``force`` the result is published with ``os.link`` (which fails when the name exists), so a file that appeared
at the output path while the run was working is never replaced, and of two concurrent writers only the first one wins.

:func:`check_writable` is the one place that judges an output path: a folder, a parent that is a file, a folder without
write permission and (without ``force``) an existing file are refused with one clear line.  The command line calls it
before any work starts; :func:`atomic_path` calls it again at write time. A path checked with ``force=False`` stays
reserved: a later write to it in this process is exclusive even if the writer passes ``force=True``."""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from pathlib import Path
from typing import Any, Iterator
import shutil

from walker_mj.exceptions import WalkerError
from walker_mj.util.jsonfile import dumps_json


class OutputError(WalkerError, OSError):
    """An output path cannot be written (a folder, a parent that is a file, no permission, disk full)."""


class OutputExistsError(OutputError, FileExistsError):
    """An output file exists and overwriting was not allowed."""


_RESERVED: set[str] = set()
"""Absolute output paths checked without --force in this process (published exclusively)."""

_CLAIMED: dict[str, str] = {}
"""Absolute output path -> the path as the command named it, for every output of this command."""

INCOMPLETE = ".incomplete"
"""Marker file in a report folder while its files are moved into place (see :func:`staged_folder`)."""


@contextlib.contextmanager
def reservation_scope() -> Iterator[None]:
    """Reservations and claims made inside the block end with it (one command-line run is one scope)."""
    before, claimed, published = set(_RESERVED), dict(_CLAIMED), set(_PUBLISHED)
    _SCOPES.append(None)
    try:
        yield
    finally:
        _SCOPES.pop()
        _RESERVED.intersection_update(before)
        _PUBLISHED.intersection_update(published)
        _CLAIMED.clear()
        _CLAIMED.update(claimed)


def claim_output(path: str | Path) -> None:
    """Record ``path`` as one output of this command; refuse a path named twice, or one inside
    (or holding) another output, before any work.

    Raises:
        OutputError: two outputs of the command would be the same file, or one would be inside the other.
    """
    key = _key(Path(path))
    for other, shown in _CLAIMED.items():
        if other == key:
            also = "" if shown == str(path) else f" (as '{shown}': the same file)"
            raise OutputError(f"output '{path}' is named twice by this command{also}: each output needs its own file")
        if key.startswith(other + os.sep) or other.startswith(key + os.sep):
            raise OutputError(f"output '{path}' and output '{shown}' overlap (one would be inside the other)")
    _CLAIMED[key] = str(path)


def _key(path: Path) -> str:
    """The identity of an output path: absolute, with symbolic links resolved (``d/x`` and ``e/x``
    for a link ``e -> d`` are one file; so are ``a/../a/x`` and ``a/x``)."""
    return os.path.realpath(path)


_PUBLISHED: set[tuple[int, int]] = set()
"""(device, inode) of every file published inside a :func:`reservation_scope` (one command): such a
file is never reported as one that "appeared while this run was working"."""

_SCOPES: list[None] = []
"""One entry per open :func:`reservation_scope`."""


def _own(path: Path) -> bool:
    """Whether the file at ``path`` is one this process published."""
    try:
        st = os.stat(path)
    except OSError:
        return False
    return (st.st_dev, st.st_ino) in _PUBLISHED


def _appeared(path: Path) -> OutputExistsError:
    """The error for an exclusive publish onto a name that exists (this run's own file said so)."""
    if _own(path):
        return OutputExistsError(
            f"output '{path}' was already written by this run (as another output); not overwritten"
        )
    return OutputExistsError(
        f"output '{path}' appeared while this run was working; it was not overwritten (use --force to overwrite)"
    )


def _remember(path: Path) -> None:
    if not _SCOPES:  # outside a command (the API): a later write is a new run's
        return
    with contextlib.suppress(OSError):
        st = os.stat(path)
        _PUBLISHED.add((st.st_dev, st.st_ino))


def _existing_ancestor(path: Path) -> Path:
    """The nearest ancestor of ``path`` (not itself) that exists."""
    parent = Path(os.path.abspath(path)).parent
    while not os.path.lexists(parent) and parent != parent.parent:
        parent = parent.parent
    return parent


def check_location(path: str | Path) -> Path:
    """Refuse an output path that no write could succeed on, whatever ``--force`` says.

    Raises:
        OutputError: ``path`` is a folder, a symbolic link or not a regular file, a parent is a file,
            or the folder it goes into cannot be written by this user.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"output '{path}' is a folder, not a file")
    if path.is_symlink():  # publishing renames onto the name: it would replace the link, not its target
        raise OutputError(f"output '{path}' is a symbolic link (to '{os.readlink(path)}'); name the file itself")
    if os.path.lexists(path) and not path.is_file():  # a device, a pipe, a socket: never replaced
        raise OutputError(f"output '{path}' exists and is not a regular file")
    anc = _existing_ancestor(path)
    if not anc.is_dir():
        raise OutputError(f"cannot create output '{path}': '{anc}' is a file, not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write output '{path}': folder '{anc}' is not writable (permission denied)")
    return path


def check_writable(path: str | Path, force: bool = True) -> Path:
    """Return ``path`` as a Path after :func:`check_location`; without ``force`` refuse an existing
    file and reserve the path for an exclusive write."""
    path = check_location(path)
    if not force:
        if os.path.lexists(path):
            if _own(path):
                raise _appeared(path)
            raise OutputExistsError(f"output '{path}' exists (use --force to overwrite)")
        _RESERVED.add(_key(path))
    return path


def _publish(tmp: Path, path: Path, exclusive: bool) -> None:
    """Move the finished temporary file onto ``path`` (never replacing a file when ``exclusive``)."""
    if not exclusive:
        os.replace(tmp, path)
    else:
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise _appeared(path) from None
        except OSError as exc:  # a file system without hard links: claim the name first, then rename onto it
            if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EMLINK, errno.EXDEV):
                raise
            try:
                os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
            except FileExistsError:
                raise _appeared(path) from None
            os.replace(tmp, path)
        else:
            os.unlink(tmp)
    _remember(path)


TEMP_PREFIX = ".wm-"
"""Start of every temporary's name (short: a legal output name leaves room for it)."""


def _make_temporary(path: Path, suffix: str) -> Path:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=TEMP_PREFIX, suffix=suffix[-16:])
    except OSError as exc:
        raise OutputError(f"cannot write output '{path}': {exc.strerror or exc}") from None
    os.close(fd)
    # mkstemp creates 0600 files; give the result the usual permissions (0666 less the umask)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    return Path(tmp)


@contextlib.contextmanager
def atomic_path(path: str | Path, force: bool = True, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; publish it onto ``path`` on success.

    On any exception (SIGTERM included, see :mod:`walker_mj.util.signals`) the
    temporary file is removed and ``path`` is left untouched.  Without ``force``
    (or when ``path`` was reserved by :func:`check_writable`) an existing file is
    never replaced, even one that appeared during the run.

    Raises:
        OutputExistsError: the file exists (or appeared) and overwriting is not allowed.
        OutputError: the path cannot be written (see :func:`check_location`), or writing failed.
    """
    path = check_writable(path, force)
    exclusive = not force or _key(path) in _RESERVED
    tmp = _make_temporary(path, suffix or path.suffix or ".tmp")
    try:
        yield tmp
        _publish(tmp, path, exclusive)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        if isinstance(exc, OSError) and not isinstance(exc, WalkerError):
            raise OutputError(f"writing '{path}' failed: {exc.strerror or exc}") from None
        raise
    _RESERVED.discard(_key(path))


def atomic_write_text(path: str | Path, text: str, force: bool = True) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"), force)


def atomic_write_bytes(path: str | Path, data: bytes, force: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path, force) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def atomic_write_json(path: str | Path, obj: Any, force: bool = True) -> Path:
    """Serialise ``obj`` to standard JSON first (see :func:`walker_mj.util.jsonfile.dumps_json`),
    then write it atomically (sorted keys, stable)."""
    return atomic_write_text(path, dumps_json(obj, indent=2, sort_keys=True) + "\n", force)


@contextlib.contextmanager
def staged_folder(path: str | Path, force: bool = True) -> Iterator[Path]:
    """Yield an empty temporary folder inside ``path``; on success move its files into ``path``.

    A command writes its whole report into the yielded folder (``path/.wm-XXXX``); only when
    every file is written are they moved into place (one rename each; files of ``path`` this run
    did not write are kept).  While they move, ``path/.incomplete`` marks the folder (a run killed
    in that window leaves the marker).  On any exception nothing is published, the temporary
    folder is removed, and so is ``path`` if this call created it: no partial report.  Without
    ``force`` (or for a reserved file) an existing file is never replaced.

    Raises:
        OutputError: ``path`` is not a folder, or writing failed.
    """
    path = Path(path)
    if os.path.lexists(path) and not path.is_dir():
        raise OutputError(f"output '{path}' exists and is not a folder")
    created = not path.exists()
    try:
        path.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(dir=path, prefix=TEMP_PREFIX))
    except OSError as exc:
        raise OutputError(f"cannot write output '{path}': {exc.strerror or exc}") from None
    done = False
    try:
        yield stage
        _publish_folder(stage, path, force)
        done = True
    except OSError as exc:
        if isinstance(exc, WalkerError):
            raise
        raise OutputError(f"writing '{path}' failed: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if created and not done:
            with contextlib.suppress(OSError):
                path.rmdir()  # only if empty: what this call made


def _publish_folder(stage: Path, path: Path, force: bool) -> None:
    """Move every file under ``stage`` to the same place under ``path`` (see :func:`staged_folder`)."""
    files = sorted(p for p in stage.rglob("*") if p.is_file())
    marker = path / INCOMPLETE
    marker.write_text("a walker-mj run was moving its files into this folder and did not finish\n")
    for src in files:
        dest = path / src.relative_to(stage)
        check_location(dest)
        dest.parent.mkdir(parents=True, exist_ok=True)
        _publish(src, dest, exclusive=not force or _key(dest) in _RESERVED)
        if src.exists():
            src.unlink()
    marker.unlink(missing_ok=True)
