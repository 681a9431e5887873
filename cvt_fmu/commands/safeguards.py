"""What both command lines (``cvt-fmu``, ``powertrain-demo``) do about outputs and signals.

The rule (README): bad input on a command line is one line on stderr and exit code 2,
before any long work, and no file that existed is touched unless the new one is
complete. This module holds the pieces both command lines share:

* :func:`output_file` and :func:`output_folder` check, before the work, that an
  output can be written: the folder exists and a file can be created in it (tried for
  real, by creating and deleting a temporary file: permission bits say nothing for
  root, and a read-only file system or ``/sys`` refuse root too), and an existing
  target is a regular file (a device such as ``/dev/full`` is never replaced by a
  file) or a folder, as the option wants. :func:`distinct_paths` refuses two
  options naming the same file (one would overwrite the other).
* :class:`StagedOutputs` writes every output of a command to a temporary file beside
  its target and, once all are complete, renames them into place all or none (see
  :meth:`StagedOutputs.commit`).
* :func:`interrupts_raise` makes SIGINT and SIGTERM raise :class:`Interrupted` (so
  ``finally`` blocks remove temporary files and the command exits 130 or 143);
  :class:`SignalFlag` makes them only set a flag, for code that must not be cut
  mid-way. Neither installs a handler over a signal the process inherited as ignored
  (``nohup``, a background job of a non-interactive shell): it stays ignored.

Messages follow :mod:`cvt_fmu.errors`: they name the option, its value and what is
accepted; :func:`error_line` makes one line of them.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import tempfile
import threading
from pathlib import Path

from ..errors import CvtFmuError, InputError

__all__ = [
    "Interrupted",
    "OutputError",
    "SignalFlag",
    "StagedOutputs",
    "distinct_paths",
    "error_line",
    "fsync_file",
    "interrupts_raise",
    "new_file_beside",
    "output_file",
    "output_folder",
    "signal_name",
]

#: the signals that stop a command (Ctrl-C, and the polite kill)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class OutputError(CvtFmuError, OSError):
    """An output could not be written; nothing was changed (the message says what)."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; ``signal_number`` says which (exit code 128 + it)."""

    def __init__(self, signal_number: int = signal.SIGINT):
        super().__init__(signal.Signals(signal_number).name)
        self.signal_number = int(signal_number)


def signal_name(exc: BaseException) -> tuple[int, str]:
    """(number, name) of the signal behind a KeyboardInterrupt (plain ones are SIGINT)."""
    number = int(getattr(exc, "signal_number", signal.SIGINT))
    return number, signal.Signals(number).name


def error_line(prog: str, exc: BaseException) -> str:
    """``prog: error: message`` on one line, whatever whitespace the message carries."""
    return f"{prog}: error: {' '.join(str(exc).split())}"


# ------------------------------------------------------------------- output paths


def output_file(path: str | os.PathLike | None, option: str) -> Path | None:
    """Check, before the work, that ``path`` can be written as a file; return it as a Path.

    Refused (InputError naming ``option``): a folder; an existing path that is not a
    regular file (a device, a pipe, a socket); a folder that does not exist or cannot
    be written. ``None`` (option not given) passes through.
    """
    if path is None:
        return None
    text = os.fspath(path)
    out = Path(text)
    if out.is_dir():
        raise InputError(f"{option} {text!r} is a folder, not a file")
    if out.exists() and not out.is_file():
        raise InputError(f"{option} {text!r} exists and is not a regular file (a device, "
                         f"pipe or socket is never replaced); name a file")
    folder = out.parent
    if not folder.exists():
        raise InputError(f"{option} {text!r}: folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise InputError(f"{option} {text!r}: {str(folder)!r} is a file, not a folder")
    _try_writing(folder, option, text)
    return out


def output_folder(path: str | os.PathLike, option: str) -> Path:
    """Check, before the work, that files can be written into the folder ``path``.

    The folder may not exist yet (the command creates it): then the nearest existing
    folder above it must be writable. Refused (InputError naming ``option``): an
    existing file where the folder is expected, or a folder that cannot be written.
    """
    text = os.fspath(path)
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} {text!r} is a file, not a folder")
    existing = next(p for p in (out.absolute(), *out.absolute().parents) if p.exists())
    if not existing.is_dir():
        raise InputError(f"{option} {text!r}: {str(existing)!r} is a file, not a folder")
    _try_writing(existing, option, text)
    return out


def _try_writing(folder: Path, option: str, text: str) -> None:
    """Create and delete a temporary file in ``folder``: the only test that binds root."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".cvt-fmu-write-test-", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{option} {text!r}: folder {str(folder)!r} cannot be written "
                         f"({exc.strerror or exc})") from None


def distinct_paths(paths: dict[str, Path | None]) -> None:
    """Refuse two options (``{"--json": path, "--rrd": path, ...}``) naming one file."""
    seen: dict[Path, str] = {}
    for option, path in paths.items():
        if path is None:
            continue
        key = Path(path).resolve()
        if key in seen:
            raise InputError(f"{seen[key]} and {option} name the same file {str(path)!r}; "
                             f"each needs its own (one would overwrite the other)")
        seen[key] = option


# ------------------------------------------------------------------ staged outputs


def new_file_beside(target: Path) -> Path:
    """A new empty file in ``target``'s folder, hidden, with the mode of a new file.

    (``mkstemp`` makes it private, 0600; a result file gets the usual 0666 & ~umask.)
    """
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".partial",
                                dir=target.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
    finally:
        os.close(fd)
    return Path(name)


def fsync_file(path: Path) -> None:
    """Flush a written file to disk (before it is renamed over a previous one)."""
    with open(path, "rb") as stream:
        os.fsync(stream.fileno())


class StagedOutputs:
    """A command's outputs, each written beside its target, renamed into place together.

    ``stage(target)`` gives the temporary file to write ``target``'s content into
    (``write_bytes`` does both); ``commit()`` renames them all; leaving the ``with``
    block removes whatever was not renamed (after a failure, an interrupt, or when
    nothing was committed), so no temporary file stays behind.
    """

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path]] = []  # (temporary, target)
        self.committed = False

    def __enter__(self) -> StagedOutputs:
        return self

    def __exit__(self, *exc) -> bool:
        for tmp, _ in self._staged:
            tmp.unlink(missing_ok=True)
        return False

    @property
    def targets(self) -> list[Path]:
        return [target for _, target in self._staged]

    def stage(self, target: str | os.PathLike) -> Path:
        target = Path(target)
        try:
            tmp = new_file_beside(target)
        except OSError as exc:
            raise self.write_error(target, exc) from None
        self._staged.append((tmp, target))
        return tmp

    def write_bytes(self, target: str | os.PathLike, payload: bytes) -> Path:
        tmp = self.stage(target)
        try:
            tmp.write_bytes(payload)
        except OSError as exc:
            raise self.write_error(target, exc) from None
        return tmp

    def write_error(self, target: Path, exc: BaseException) -> OutputError:
        """The one-line error for ``target`` failing: what failed, and that nothing changed."""
        detail = getattr(exc, "strerror", None) or exc
        kept = ", ".join(dict.fromkeys(str(t) for t in (*self.targets, target)))
        return OutputError(f"{str(target)!r} cannot be written ({detail}); no output was "
                           f"changed ({kept} left as they were)")

    def commit(self) -> None:
        """Rename every staged file over its target: all of them, or none.

        Each staged file is flushed to disk first. The renames then run with SIGINT
        and SIGTERM deferred (:func:`signals_deferred`): a Ctrl-C between two renames
        takes effect after the last one, so it cannot leave a new JSON beside an old
        recording. Blocking the signals with ``pthread_sigmask`` would not do: it
        blocks them in this thread only, another thread (Rerun's, numba's, tqdm's)
        would take the signal and Python would still run the handler here, between
        two renames. If a rename fails (OSError), the renames already done are undone:
        the previous file, kept as a hard link (a copy where the file system has no
        hard links) until every rename succeeded, is put back, or the new file is
        removed where there was none; then :class:`OutputError` says nothing was
        changed. Not covered: a SIGKILL or a power cut between two renames (POSIX has
        no atomic rename of two files).
        """
        for tmp, target in self._staged:
            try:
                fsync_file(tmp)
            except OSError as exc:
                raise self.write_error(target, exc) from None
        with signals_deferred():
            done: list[tuple[Path, Path | None]] = []  # (target, its previous file)
            try:
                for tmp, target in self._staged:
                    previous = _keep_previous(target)
                    try:
                        os.replace(tmp, target)
                    except BaseException:
                        if previous is not None:
                            previous.unlink(missing_ok=True)
                        raise
                    done.append((target, previous))
            except BaseException as exc:
                _undo(done)
                if isinstance(exc, OSError):
                    raise self.write_error(self._staged[len(done)][1], exc) from None
                raise
            for _, previous in done:
                if previous is not None:
                    previous.unlink(missing_ok=True)
            self.committed = True


def _keep_previous(target: Path) -> Path | None:
    """A second name for the file at ``target`` (to put back if a later rename fails)."""
    if not target.is_file():
        return None
    keep = target.with_name(f".{target.name}.{secrets.token_hex(4)}.previous")
    try:
        os.link(target, keep)
    except OSError:  # no hard links here (some FUSE or FAT file systems): copy it
        shutil.copy2(target, keep)
    return keep


def _undo(done: list[tuple[Path, Path | None]]) -> None:
    for target, previous in reversed(done):
        if previous is None:
            target.unlink(missing_ok=True)
        else:
            os.replace(previous, target)


# ------------------------------------------------------------------------ signals


def _install(handler) -> dict[int, object]:
    """Set ``handler`` for the stop signals not inherited as ignored; the previous ones.

    Outside the main thread (a Dask worker) Python cannot handle signals: nothing is set.
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for signum in STOP_SIGNALS:
        if signal.getsignal(signum) is signal.SIG_IGN:
            continue  # nohup, or a background job: the user asked for it to be ignored
        previous[signum] = signal.signal(signum, handler)
    return previous


def _restore(previous: dict[int, object]) -> None:
    for signum, handler in previous.items():
        # None: a handler not set from Python (embedding code); the default is closest
        signal.signal(signum, signal.SIG_DFL if handler is None else handler)


@contextlib.contextmanager
def interrupts_raise():
    """Inside: SIGINT and SIGTERM raise :class:`Interrupted` (ignored ones stay ignored)."""

    def handler(signum, _frame):
        raise Interrupted(signum)

    previous = _install(handler)
    try:
        yield
    finally:
        _restore(previous)


class SignalFlag:
    """While installed, SIGINT and SIGTERM only set ``signal_number`` (the first one).

    For code that must not be cut mid-way and looks at the flag when it can stop: the
    co-simulation between steps (the FMUs' Python code runs in this interpreter, and a
    KeyboardInterrupt raised inside an FMU's callback becomes an FMU error or is lost),
    a pair of renames.
    """

    def __init__(self) -> None:
        self.signal_number = 0
        self._previous: dict[int, object] = {}

    @property
    def name(self) -> str:
        return signal.Signals(self.signal_number).name if self.signal_number else ""

    def _handle(self, signum, _frame) -> None:
        self.signal_number = self.signal_number or signum

    def install(self) -> None:
        self._previous = _install(self._handle)

    def uninstall(self) -> None:
        _restore(self._previous)
        self._previous = {}


@contextlib.contextmanager
def signals_deferred():
    """SIGINT and SIGTERM arriving inside take effect when the block is left."""
    flag = SignalFlag()
    flag.install()
    try:
        yield flag
    finally:
        flag.uninstall()
        if flag.signal_number:
            signal.raise_signal(flag.signal_number)
