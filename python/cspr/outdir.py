"""The output folder of ``cspr simulate``: what cspr may write, replace and
remove there, and nothing else.

A manifest, :data:`MANIFEST`, lists the files cspr wrote into the folder by
name with their SHA-256. The rules:

- cspr only ever acts on plain file names inside the folder. A manifest entry
  that is not one (``../x``, ``/etc/x``, ``a/b``, ``..``) is refused with
  :class:`OutputDirError`, even with ``force``: nothing outside the folder is
  removed or overwritten on the word of a manifest.
- A folder holding a file the manifest does not list, a listed file changed
  since (its digest differs), or a symlink (cspr never writes one) is refused
  unless ``force`` is given. With ``force`` such files are left alone, except
  those with the name of an output, which are replaced: a symlink is replaced
  by the new file, never written through.
- Each output is written to a temporary file in the same folder, named
  ``.<output>.<8 hex digits>.part`` (:func:`temporary_name`; its name
  recorded in the manifest first), then renamed over the target with
  ``os.replace``, so a reader sees the old file or the new one, never a part.
  The manifest itself is written the same way. A run interrupted at any point
  (Ctrl-C, a kill) leaves a folder the next run accepts: a left-over
  temporary file is listed in the manifest and removed, and an output caught
  between its rename and the manifest update is listed with both digests.
  The manifest's ``partial`` list may name only such temporary names: a
  manifest whose list names anything else (``victim.txt``) is not trusted,
  and nothing it lists is removed, with ``force`` or without.
- One run writes each output name once: a second :meth:`OutputDir.open` of
  a name already written in the run raises :class:`OutputDirError`, so that
  one output never silently replaces another (two plots named alike).
- At the end of a run, :meth:`OutputDir.finish` removes what an earlier run
  wrote and this one did not (a stale plot), if it is unchanged.

The folder given by the user (``--out``) may itself be a symlink to a folder.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import secrets
import stat
from typing import IO, Dict, Iterator, List, Optional, Set

#: Name of the file, in the output folder, that lists what cspr wrote there.
MANIFEST = ".cspr-manifest.json"
_MANIFEST_TMP = MANIFEST + ".tmp"
_DIGEST = re.compile(r"[0-9a-f]{64}\Z")
#: Hex digits of the random part of a temporary name.
_TOKEN_BYTES = 4
_TEMPORARY = re.compile(r"\.(.+)\.[0-9a-f]{%d}\.part\Z" % (2 * _TOKEN_BYTES), re.S)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_BINARY = getattr(os, "O_BINARY", 0)


class OutputDirError(Exception):
    """An output folder cspr refuses to write into, with the reason."""


def is_plain_name(name: object) -> bool:
    """True if `name` names a file directly inside a folder: a non-empty
    string with no path separator, drive colon or NUL, not ``.`` or ``..``."""
    return (
        isinstance(name, str)
        and name not in ("", ".", "..")
        and not any(c in name for c in "/\\:\0")
        and os.path.basename(name) == name
        and not os.path.isabs(name)
    )


def temporary_name(name: str) -> str:
    """A fresh temporary name for output `name`: ``.<name>.<8 hex>.part``."""
    return f".{name}.{secrets.token_hex(_TOKEN_BYTES)}.part"


def is_temporary_name(name: object) -> bool:
    """True if `name` has the form of :func:`temporary_name` for a plain
    output name (the only names a manifest's ``partial`` list may hold)."""
    if not is_plain_name(name):
        return False
    m = _TEMPORARY.match(name)  # type: ignore[arg-type]
    return m is not None and is_plain_name(m.group(1)) and m.group(1) not in (MANIFEST, _MANIFEST_TMP)


def digest(path: str) -> str:
    """SHA-256 of the regular file at `path`; a symlink raises OSError
    (ELOOP) where the platform has ``O_NOFOLLOW``."""
    h = hashlib.sha256()
    fd = os.open(path, os.O_RDONLY | _NOFOLLOW | _BINARY)
    with os.fdopen(fd, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _regular(path: str) -> bool:
    """True if `path` is a regular file itself (not a symlink to one)."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def _digest_or_none(path: str) -> Optional[str]:
    if not _regular(path):
        return None
    try:
        return digest(path)
    except OSError:
        return None


class OutputDir:
    """An output folder that cspr writes into without touching anyone
    else's files (see the module's rules).

    >>> import tempfile, os
    >>> d = OutputDir(os.path.join(tempfile.mkdtemp(), "out"))
    >>> with d.open("a.txt", "w") as f:
    ...     _ = f.write("hello")
    >>> d.finish()
    []
    >>> sorted(os.listdir(d.path))
    ['.cspr-manifest.json', 'a.txt']
    """

    def __init__(self, path: str, force: bool = False):
        self.path = os.fspath(path)
        self.force = force
        #: What the earlier runs wrote: name -> accepted digests.
        self.known: Dict[str, List[str]] = {}
        #: What this run wrote: name -> digest.
        self.written: Dict[str, str] = {}
        #: Temporary files that may exist in the folder (ours, incomplete).
        self.partial: Set[str] = set()
        #: Outputs between their rename and the manifest update: name -> digests.
        self._moving: Dict[str, List[str]] = {}
        self._started = False
        if os.path.exists(self.path) and not os.path.isdir(self.path):
            raise OutputDirError(f"--out {self.path}: exists and is not a folder")
        problem = self._read_manifest()
        foreign = self._foreign()
        if problem is not None:
            foreign.insert(0, f"{MANIFEST} ({problem})")
        if foreign and not force:
            shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
            raise OutputDirError(
                f"--out {self.path}: the folder holds files cspr did not write or that changed "
                f"since ({shown}); choose another folder or pass --force to write into it anyway "
                "(files with an output's name are then replaced, the others left alone)"
            )

    # ------------------------------------------------------------ reading

    def _manifest_path(self) -> str:
        return os.path.join(self.path, MANIFEST)

    def _read_manifest(self) -> Optional[str]:
        """Loads the manifest into `known` and `partial`; returns why it is
        not trusted (then both stay empty), or None. Raises OutputDirError
        for an entry that is not a plain file name."""
        path = self._manifest_path()
        if not os.path.lexists(path):
            return None
        if not _regular(path):
            return "not a regular file"
        try:
            fd = os.open(path, os.O_RDONLY | _NOFOLLOW | _BINARY)
            with os.fdopen(fd, "rb") as f:
                data = json.loads(f.read().decode("utf-8"))
        except (OSError, ValueError, RecursionError) as e:
            return f"unreadable: {e}"
        files = data.get("files", {}) if isinstance(data, dict) else None
        partial = data.get("partial", []) if isinstance(data, dict) else None
        if not isinstance(files, dict) or not isinstance(partial, list):
            return "not a cspr manifest"
        for name in list(files) + list(partial):
            if not is_plain_name(name) or name in (MANIFEST, _MANIFEST_TMP):
                raise OutputDirError(
                    f"--out {self.path}: {MANIFEST} lists {name!r}, which is not a file name "
                    "inside the folder; cspr will not remove or overwrite anything on its word. "
                    f"Remove that entry (or the manifest) and run again"
                )
        strange = [n for n in partial if not is_temporary_name(n)]
        if strange:
            return (
                f"its partial list names {strange[0]!r}, which is not a temporary name of cspr "
                "(.<output>.<8 hex digits>.part); nothing it lists is removed"
            )
        known: Dict[str, List[str]] = {}
        for name, value in files.items():
            digests = value if isinstance(value, list) else [value]
            if not digests or not all(isinstance(d, str) and _DIGEST.match(d) for d in digests):
                return f"entry {name!r} has no valid SHA-256"
            known[name] = list(digests)
        self.known = known
        self.partial = set(partial)
        return None

    def _is_ours(self, name: str) -> bool:
        path = os.path.join(self.path, name)
        if name in self.partial or name == _MANIFEST_TMP:
            return _regular(path)
        d = _digest_or_none(path)
        return d is not None and d in self.known.get(name, ())

    def _foreign(self) -> List[str]:
        """Names in the folder that are not cspr's (sorted)."""
        if not os.path.isdir(self.path):
            return []
        return sorted(n for n in os.listdir(self.path) if n != MANIFEST and not self._is_ours(n))

    # ------------------------------------------------------------ writing

    def _begin(self) -> None:
        """Makes the folder and removes what an interrupted run left half
        written (our listed temporary files only)."""
        if self._started:
            return
        os.makedirs(self.path, exist_ok=True)
        for name in sorted(self.partial | {_MANIFEST_TMP}):
            path = os.path.join(self.path, name)
            if _regular(path):
                os.unlink(path)
        self.partial = set()
        self._started = True
        self._save()

    def _save(self) -> None:
        """Writes the manifest atomically (temporary file, then rename)."""
        files: Dict[str, object] = {}
        for name in sorted(set(self.known) | set(self.written) | set(self._moving)):
            if name in self._moving:
                digests = self._moving[name]
            elif name in self.written:
                digests = [self.written[name]]
            else:
                digests = self.known[name]
            files[name] = digests[0] if len(digests) == 1 else digests
        from . import __version__

        text = json.dumps(
            {"written_by": f"cspr {__version__}", "files": files, "partial": sorted(self.partial)},
            indent=1,
        )
        tmp = os.path.join(self.path, _MANIFEST_TMP)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _BINARY, 0o666)
        with os.fdopen(fd, "wb") as f:
            f.write(text.encode("utf-8"))
        os.replace(tmp, self._manifest_path())

    @contextlib.contextmanager
    def open(self, name: str, mode: str = "wb") -> Iterator[IO]:
        """A new file `name` in the folder, open for writing (`mode` "wb" or
        "w", UTF-8 text); it replaces the old `name` only when the block ends
        without an exception, and is then listed in the manifest."""
        if not is_plain_name(name) or name in (MANIFEST, _MANIFEST_TMP):
            raise OutputDirError(f"output name {name!r} is not a plain file name")
        if mode not in ("w", "wb"):
            raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
        if name in self.written:
            raise OutputDirError(
                f"--out {self.path}: {name} was already written by this run; cspr does not "
                "replace one output by another of the same name"
            )
        self._begin()
        tmp = temporary_name(name)
        tmp_path, path = os.path.join(self.path, tmp), os.path.join(self.path, name)
        self.partial.add(tmp)
        self._save()
        try:
            fd = os.open(
                tmp_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _BINARY, 0o666
            )
            text = mode == "w"
            with os.fdopen(fd, mode, **({"encoding": "utf-8", "newline": ""} if text else {})) as f:
                yield f
                f.flush()
                os.fsync(f.fileno())
            new = digest(tmp_path)
            old = [self.written[name]] if name in self.written else self.known.get(name, [])
            self._moving[name] = [*old, new]
            self._save()
            os.replace(tmp_path, path)
            self.written[name] = new
            del self._moving[name]
            self.partial.discard(tmp)
            self._save()
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp_path)
            self.partial.discard(tmp)
            with contextlib.suppress(OSError):
                self._save()
            raise

    def finish(self) -> List[str]:
        """Removes the files an earlier run wrote that this one did not
        (stale plots, say), if they are unchanged regular files, and returns
        their names. Changed ones are left in place and dropped from the
        manifest."""
        self._begin()
        removed = []
        for name in sorted(self.known):
            if name in self.written:
                continue
            path = os.path.join(self.path, name)
            d = _digest_or_none(path)
            if d is not None and d in self.known[name]:
                os.unlink(path)
                removed.append(name)
        self.known = {}
        self._save()
        return removed
