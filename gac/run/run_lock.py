"""One process per run directory: an exclusive lock held for the whole run.

`RunLock(run_dir).acquire()` takes `flock(LOCK_EX | LOCK_NB)` on `<run dir>/.lock` and writes
its pid there; a second process on the same directory gets `RunLockedError` (a `UserError`:
one line, exit 2) naming the holder, before it reads or writes anything else. The kernel drops
an flock when its process dies however it dies (SIGKILL included), so a dead process's lock is
never stale: the next run takes it. `release()` unlinks the file and drops the lock (and removes
the run directory again if acquiring created it and the run left it empty, so a refused run
leaves no trace); a lock file unlinked under a waiting process is detected by comparing inodes
and taken afresh.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from gac.errors import UserError
from gac.run.run_dir import LOCK_FILE


class RunLockedError(UserError):
    """Another live process holds the run directory's lock."""


class RunLock:
    """The exclusive lock of one run directory (see the module doc); reentrant per instance."""

    def __init__(self, run_dir: str | Path) -> None:
        self.run_dir = Path(run_dir)
        self.path = self.run_dir / LOCK_FILE
        self._fd: int | None = None
        self._created_dir = False

    @property
    def held(self) -> bool:
        return self._fd is not None

    def acquire(self) -> None:
        """Take the lock or raise `RunLockedError`; creates the run directory if absent."""
        if self._fd is not None:
            return
        if not self.run_dir.exists():
            self.run_dir.mkdir(parents=True, exist_ok=True)
            self._created_dir = True
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_pid(fd)
                os.close(fd)
                self._undo_dir()
                who = f"process {holder}" if holder else "another process"
                raise RunLockedError(
                    f"{self.run_dir} is in use by {who} (a gac run holds {self.path}); wait for "
                    "it to end or use another hydra.run.dir"
                ) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # the holder released (unlinked) it meanwhile: lock the new file
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd

    def release(self) -> None:
        """Unlink the lock file and drop the lock (a no-op when not held)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        except OSError:  # a read-only directory: the flock still goes with the descriptor
            pass
        os.close(self._fd)
        self._fd = None
        self._undo_dir()

    def _undo_dir(self) -> None:
        if self._created_dir:
            self._created_dir = False
            try:
                self.run_dir.rmdir()  # only if empty
            except OSError:
                pass

    def __enter__(self) -> RunLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None
