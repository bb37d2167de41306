"""Atomic file writes: a reader never sees a half-written record, figure or report.

Every writer in the lab goes through here. The data is written to a temporary file in the target's
own directory (so the final :func:`os.replace` is a rename on one file system, which POSIX and
Windows make atomic) and only then moved onto the target. On any failure the temporary file is
removed and the target is left as it was.
"""
from __future__ import annotations

import contextlib
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

__all__ = ["atomic_path", "atomic_write_text", "atomic_write_bytes", "jsonable", "record_outputs", "OUTPUTS_MANIFEST"]

#: The file in a report directory that lists what each of the lab's writers put there on its last
#: run (:func:`record_outputs`).
OUTPUTS_MANIFEST = ".flightlab-outputs.json"


def _current_umask() -> int:
    """The process umask, read without changing it where the platform allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)      # no read-only way elsewhere: set and restore at once
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_current_umask()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` when the block succeeds.

    For writers that want a file name rather than a file object (``DataFrame.to_parquet``,
    ``Figure.savefig``)::

        with atomic_path("reports/fig.png") as tmp:
            fig.savefig(tmp)

    The temporary name ends with the target's suffix, so writers that infer the format from the
    suffix still do. Parent directories are created. If the block raises, the temporary file is
    removed, the target is untouched and the exception propagates.

    Parameters
    ----------
    path : str or os.PathLike
        The final file.

    Yields
    ------
    pathlib.Path
        The temporary file to write (it exists, empty, when the block starts).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=f".tmp{target.suffix}")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        # mkstemp makes the file 0600; give it the mode an ordinary open() would have
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (flushed and fsynced before the rename).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write; its parent directories are created.
    data : bytes
        The content.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    target = Path(path)
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return target


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically, encoded with ``encoding`` (newlines untranslated).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write; its parent directories are created.
    text : str
        The content.
    encoding : str
        Text encoding.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return atomic_write_bytes(path, text.encode(encoding))


def jsonable(x):
    """Recursively JSON-safe, for every results file the lab writes: numpy scalars and arrays to
    Python, NaN/inf -> null, complex -> [re, im], paths to text, objects through their ``to_dict()``."""
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, set)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [jsonable(v) for v in x.tolist()]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, (complex, np.complexfloating)):
        return [jsonable(float(x.real)), jsonable(float(x.imag))]
    if x is None or isinstance(x, str):
        return x
    if isinstance(x, Path):
        return str(x)
    if hasattr(x, "to_dict"):
        try:
            return jsonable(x.to_dict())
        except Exception:      # noqa: BLE001 - an object that cannot describe itself is written as text
            pass
    return str(x)


def _paths_in(written) -> Iterator[Path]:
    if written is None:
        return
    if isinstance(written, (str, os.PathLike)):
        yield Path(written)
    elif isinstance(written, Mapping):
        for v in written.values():
            yield from _paths_in(v)
    elif isinstance(written, (list, tuple, set)):
        for v in written:
            yield from _paths_in(v)


def record_outputs(out_dir, written, *, writer: str) -> list[str]:
    """Say what ``writer`` wrote into ``out_dir`` this run, and remove what it wrote there on an
    earlier run and did not write again, so that a re-run into the same directory leaves no stale
    figure, table or record that looks current (a report of another aircraft, a mode not flown
    this time, a part of the replay left out).

    Only files the lab listed itself in ``out_dir``'s manifest (:data:`OUTPUTS_MANIFEST`, one entry
    per writer: each file's size and modification time as written) are ever removed, and only when
    they are still as the lab left them: a file changed since (by the user, or rewritten by another
    of the lab's writers), one that another writer lists now, a symbolic link, or anything outside
    ``out_dir`` is left alone (review). Directories the removal empties go too. The manifest is
    rewritten atomically.

    Parameters
    ----------
    out_dir : str or os.PathLike
    written : path, or nested dicts / lists of paths
        Every file this run wrote (paths outside ``out_dir`` are ignored).
    writer : str
        The writer's name (``"static"``, ``"modes"``, ...): writers sharing a directory keep
        separate lists.

    Returns
    -------
    list of str
        The files removed, relative to ``out_dir``.
    """
    import json

    out = Path(out_dir).resolve()
    new: dict[str, list] = {}
    for p in _paths_in(written):
        q = Path(p)
        try:
            rel = (q.parent.resolve() / q.name).relative_to(out)
        except ValueError:
            continue
        if rel.name == OUTPUTS_MANIFEST and rel.parent == Path("."):
            continue
        try:
            st = (out / rel).lstat()
            new[rel.as_posix()] = [st.st_size, st.st_mtime_ns]
        except OSError:
            continue
    manifest = out / OUTPUTS_MANIFEST
    try:
        doc = json.loads(manifest.read_text(encoding="utf-8"))
        if not isinstance(doc, dict):
            doc = {}
    except (OSError, ValueError):
        doc = {}
    old = doc.get(writer)
    if isinstance(old, list):                       # the first manifests held names only
        old = {str(k): None for k in old}
    old = old if isinstance(old, dict) else {}
    others = {k for w, files in doc.items() if w != writer and isinstance(files, (dict, list)) for k in files}
    removed = []
    for rel in sorted(set(old) - set(new) - others):
        target = out / rel
        try:
            parent = target.parent.resolve()
            if parent != out and out not in parent.parents:
                continue
            st = target.lstat()
        except OSError:
            continue
        import stat as _stat

        if not _stat.S_ISREG(st.st_mode):
            continue                                    # a link or a directory: not a file the lab wrote
        was = old.get(rel)
        if was is not None and [st.st_size, st.st_mtime_ns] != list(was):
            continue                                    # changed since the lab wrote it
        with contextlib.suppress(OSError):
            target.unlink()
            removed.append(rel)
            d = target.parent
            while d != out and out in d.resolve().parents and not any(d.iterdir()):
                d.rmdir()
                d = d.parent
    doc[writer] = {k: new[k] for k in sorted(new)}
    atomic_write_text(manifest, json.dumps(doc, indent=1, sort_keys=True) + "\n")
    return removed
