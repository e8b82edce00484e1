"""Toolchain of the compiled QP data: C compiler detection, code generation, compile cache.

CasADi writes C code for an SX function; it is compiled with the system C
compiler into a shared library named after a hash of the serialised
function and kept in :func:`cache_directory`, so a change of the formulation
or of the parameters builds a new library and an unchanged one is loaded
from disk.

A library found in the cache is loaded at once. Otherwise
:func:`compile_function` returns a :class:`Compilation` and the caller
evaluates the function with CasADi's interpreter (the same operations in the
same order: bit-identical results, ~4-7x slower evaluation). After
:data:`START_AFTER_EVALUATIONS` evaluations (a run long enough to profit) the
C compiler starts in the background (a child process in its own process
group, at lower CPU priority); :meth:`Compilation.poll` hands over the
compiled function once the library is in the cache. The library is written under a temporary name
in the cache folder and renamed (``os.replace``), so another process never
loads a half-written file; a lock file (``flock``) lets one process compile
while the others keep interpreting and pick the library up when it appears.

A compilation never outlives its process: at exit (:mod:`atexit`, or
:func:`abandon_compilations` from the command line's signal handling) a
finished library is still moved into the cache, a running compiler is
killed with its process group and its scratch files removed. Without a C
compiler everything runs on the interpreter (one log line).
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import hashlib
import io
import logging
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import casadi as ca

try:
    import fcntl
except ImportError:  # not POSIX (no flock, no process groups): interpreter only
    fcntl = None

logger = logging.getLogger(__name__)

#: Values of ``$VISIWALK_COMPILE``.
COMPILE_MODES = ("background", "foreground", "off")

#: Optimisation level of the compiled QP data (-O1: ~2.5x faster evaluation than -O0
#: for ~2.5x the compile time; both give the interpreter's results bit for bit).
OPTIMISATION = "-O1"

#: Evaluations on the interpreter before the background compile starts. The
#: interpreter costs ~50 us more per evaluation of the position QP data and the
#: compiler ~3 s of CPU, which an exit before the end wastes: a short run (one
#: 360-iteration walk) stays interpreted (+~20 ms) and starts no compiler; a long
#: one (``visiwalk paper``, a campaign worker) compiles and switches.
START_AFTER_EVALUATIONS = 1000

#: Seconds between two checks of a running compilation by :meth:`Compilation.poll`.
POLL_SECONDS = 0.05

#: CPU priority (nice increment) of the background C compiler.
COMPILER_NICENESS = 10

#: Compilations of this process still running or waiting for another process.
_PENDING: set[Compilation] = set()
_ATEXIT_REGISTERED = False
_NO_COMPILER_LOGGED = False


def compiler() -> str | None:
    """The C compiler used to compile QP data functions (``$CC``, gcc or cc), or None."""
    for candidate in (os.environ.get("CC"), "gcc", "cc"):
        if candidate and shutil.which(candidate):
            return shutil.which(candidate)
    return None


def cache_directory() -> Path:
    """Where compiled QP data functions are kept (``$VISIWALK_CACHE_DIR`` or the user cache)."""
    configured = os.environ.get("VISIWALK_CACHE_DIR")
    if configured:
        return Path(configured)
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "visiwalk" / f"casadi-{ca.__version__}"


def library_path(function: ca.Function) -> Path:
    """The cache file of ``function``'s compiled library (named after a hash of its serialisation)."""
    digest = hashlib.sha256(function.serialize().encode()).hexdigest()[:20]
    return cache_directory() / f"{function.name()}_{digest}.so"


def compile_function(function: ca.Function, wait: bool = False) -> ca.Function | Compilation:
    """The compiled form of an SX function: from the cache, or being compiled in the background.

    ``$VISIWALK_COMPILE`` chooses the mode: ``background`` (default),
    ``foreground`` (as ``wait``: warm the cache once, or time compiled code
    from the first iteration) or ``off`` (CasADi's interpreter only).

    Args:
        function: The SX function (evaluated by CasADi's interpreter until compiled).
        wait: Block until the library is built (foreground compile) and return it.

    Returns:
        The loaded library when it is in the cache (or ``wait``); else a
        :class:`Compilation` (not started: it starts after
        :data:`START_AFTER_EVALUATIONS` polls) whose :meth:`~Compilation.poll`
        gives the compiled function when ready. ``function`` itself when there is no C compiler
        or the cache folder cannot be used.
    """
    global _NO_COMPILER_LOGGED
    mode = os.environ.get("VISIWALK_COMPILE") or "background"
    if mode not in COMPILE_MODES:
        logger.warning("VISIWALK_COMPILE=%s is none of %s; compiling in the background",
                       mode, ", ".join(COMPILE_MODES))
    if mode == "off":
        return function
    wait = wait or mode == "foreground"
    cc = compiler() if fcntl is not None else None
    if cc is None:
        if not _NO_COMPILER_LOGGED:
            logger.info("no C compiler ($CC, gcc or cc) on a POSIX system: QP data evaluated by "
                        "CasADi's interpreter")
            _NO_COMPILER_LOGGED = True
        return function
    try:
        library = library_path(function)
        if library.exists():
            return _load(function, library)
        library.parent.mkdir(parents=True, exist_ok=True)
    except (OSError, RuntimeError) as error:
        logger.warning("cannot use the compile cache for %s (%s); using CasADi's interpreter",
                       function.name(), error)
        return function
    compilation = Compilation(function, library, cc)
    return compilation.wait() if wait else compilation


def _load(function: ca.Function, library: Path) -> ca.Function:
    """The library's function, or ``function`` (the interpreter) when it cannot be loaded."""
    try:
        return ca.external(function.name(), str(library))
    except RuntimeError as error:
        logger.warning("cannot load %s (%s); using CasADi's interpreter", library, error)
        return function


def _die_with_parent() -> None:  # pragma: no cover - runs in the child between fork and exec
    """Ask Linux to send SIGTERM to the compiler when the process that started it dies."""
    _PRCTL(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


try:
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl if sys.platform.startswith("linux") else None
except (OSError, AttributeError):  # no C library handle
    _PRCTL = None


class Compilation:
    """A function's library being compiled in the background (or by another process).

    Created by :func:`compile_function` on a cache miss; nothing runs until
    :meth:`start` (called by :meth:`poll` after :data:`START_AFTER_EVALUATIONS`
    polls, or by :meth:`wait`). Starting tries to take the library's lock
    file: the owner generates the C code and starts the compiler; a process
    that finds the lock taken waits for the library to appear (and takes
    over if the owner dies). Call :meth:`poll` once per evaluation (cheap,
    rate-limited) from the thread that evaluates the function.

    Args:
        function: The SX function (the interpreter until the library is ready).
        library: The cache file to build.
        cc: The C compiler.
    """

    def __init__(self, function: ca.Function, library: Path, cc: str):
        self.function = function
        self.library = library
        self.cc = cc
        self.result: ca.Function | None = None
        self._owner_pid = os.getpid()
        self._process: subprocess.Popen | None = None
        self._scratch: Path | None = None
        self._lock: int | None = None
        self._started: float | None = None
        self._polls = 0
        self._next_poll = 0.0
        self._waiting_logged = False
        self._foreground = False

    @property
    def started(self) -> bool:
        """Whether :meth:`start` was called."""
        return self._started is not None

    @property
    def done(self) -> bool:
        """Whether :attr:`result` is final (compiled library, or the interpreter after a failure)."""
        return self.result is not None

    def poll(self) -> ca.Function | None:
        """The function to switch to when it is ready (the library, or the interpreter after a failure).

        None while the compiler still runs; checks at most every
        :data:`POLL_SECONDS`.
        """
        if self.result is not None:
            return self.result
        self._polls += 1
        if self._polls < START_AFTER_EVALUATIONS:
            return None
        now = time.monotonic()
        if now < self._next_poll:
            return None
        self._next_poll = now + POLL_SECONDS
        if self._started is None:
            self.start()
        else:
            self._advance(block=False)
        return self.result

    def start(self) -> None:
        """Start compiling (or waiting for the process that holds the lock); at most once."""
        if self._started is not None or self.result is not None:
            return
        self._started = time.monotonic()
        _register(self)
        self._guarded(self._try_start)

    def wait(self) -> ca.Function:
        """Block until the library is built (or the compile failed) and return the final function.

        A compiler started here runs at normal priority (the caller waits for it).
        """
        if self._started is None:
            self._foreground = True
        self.start()
        while self.result is None:
            self._advance(block=True)
            if self.result is None:
                time.sleep(POLL_SECONDS)
        return self.result

    def abandon(self) -> None:
        """Stop for good: a finished library still goes into the cache; a running compiler is killed."""
        if self.result is not None or os.getpid() != self._owner_pid:
            return
        process = self._process
        if process is not None and process.poll() is None:
            self._kill()
            logger.info("abandoned the compile of %s at exit after %.1f s (it had not finished)",
                        self.function.name(), time.monotonic() - (self._started or 0.0))
        elif process is not None:
            self._finish(process.returncode)
        self.result = self.result or self.function
        self._release()

    # ------------------------------------------------------------------ internals
    def _try_start(self) -> None:
        """Take the lock and start the compiler; or leave the compile to the process holding it."""
        if self._lock is None:
            descriptor = os.open(f"{self.library}.lock", os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(descriptor)
                if not self._waiting_logged:
                    logger.info("%s is being compiled by another process; CasADi's interpreter meanwhile",
                                self.function.name())
                    self._waiting_logged = True
                return
            self._lock = descriptor
        if self.library.exists():  # built by the previous holder of the lock
            self._complete(_load(self.function, self.library))
            return
        # Scratch folders of this library left by a holder of the lock that was
        # killed outright (SIGKILL): nobody else can be using them now.
        prefix = f"build-{self.library.stem.rsplit('_', 1)[-1]}-"  # not the C file's name: CasADi refuses it
        for stale in self.library.parent.glob(f"{prefix}*.tmp"):
            shutil.rmtree(stale, ignore_errors=True)
        self._scratch = Path(tempfile.mkdtemp(prefix=prefix, suffix=".tmp", dir=self.library.parent))
        source = self._scratch / f"{self.library.stem}.c"
        generator = ca.CodeGenerator(source.name, {"with_header": False})
        generator.add(self.function)
        generator.generate(f"{self._scratch}{os.sep}")
        single_threaded = threading.active_count() == 1  # fork + Python in the child is safe
        with open(self._scratch / "cc.log", "wb") as log:
            self._process = subprocess.Popen(
                [self.cc, OPTIMISATION, "-fPIC", "-shared", str(source), "-o",
                 str(self._scratch / self.library.name)],
                stdin=subprocess.DEVNULL, stdout=log, stderr=log, process_group=0,
                preexec_fn=_die_with_parent if _PRCTL is not None and single_threaded else None)
        if self._foreground:
            logger.info("compiling %s to %s", self.function.name(), self.library)
            return
        with contextlib.suppress(OSError):
            os.setpriority(os.PRIO_PGRP, self._process.pid, COMPILER_NICENESS)
        logger.info("compiling %s in the background to %s (CasADi's interpreter meanwhile)",
                    self.function.name(), self.library)

    def _guarded(self, step) -> None:
        """Run ``step``; on a file-system or CasADi error fall back to the interpreter for good.

        Anything else (a signal's exception) kills the compiler and removes
        its files before it propagates.
        """
        try:
            step()
        except (OSError, RuntimeError) as error:
            logger.warning("cannot compile %s (%s); using CasADi's interpreter", self.function.name(), error)
            self._complete(self.function)
        except BaseException:
            self._release()
            raise

    def _advance(self, block: bool) -> None:
        """One step: collect a finished compiler, or look for another process's library."""
        self._guarded(lambda: self._step(block))

    def _step(self, block: bool) -> None:
        if os.getpid() != self._owner_pid:  # a forked child: the compiler and its files are the parent's
            self._adopt()
        if self._process is not None:
            code = self._process.wait() if block else self._process.poll()
            if code is not None:
                self._finish(code)
            return
        if self.library.exists():
            self._complete(_load(self.function, self.library))
            return
        self._try_start()  # the other process may have died: take over

    def _adopt(self) -> None:
        """In a forked child: forget the parent's compiler, scratch folder and lock (left to it)."""
        if self._lock is not None:
            os.close(self._lock)  # the child's copy only: the parent's descriptor keeps the lock
        self._process = self._scratch = self._lock = None
        self._owner_pid = os.getpid()
        _PENDING.add(self)

    def _finish(self, code: int) -> None:
        """Move the compiler's output into the cache (or log its failure) and load it."""
        built = self._scratch / self.library.name
        if code == 0 and built.exists():
            os.replace(built, self.library)
            logger.info("compiled %s in %.1f s; switching from CasADi's interpreter",
                        self.function.name(), time.monotonic() - self._started)
            self._complete(_load(self.function, self.library))
        else:
            log = (self._scratch / "cc.log").read_text(errors="replace").strip()
            logger.warning("cannot compile %s (%s exited with %s: %s); using CasADi's interpreter",
                           self.function.name(), Path(self.cc).name, code, log[-500:] or "no output")
            self._complete(self.function)

    def _complete(self, function: ca.Function) -> None:
        self.result = function
        self._release()

    def _kill(self) -> None:
        """Kill the compiler and its children (its own process group) and reap it."""
        process = self._process
        if process is not None and process.poll() is None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(process.pid, signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(timeout=5.0)

    def _release(self) -> None:
        """Kill a running compiler, remove the scratch folder, drop the lock file, forget this compilation."""
        self._kill()
        if self._scratch is not None:
            shutil.rmtree(self._scratch, ignore_errors=True)
            self._scratch = None
        if self._lock is not None:
            with contextlib.suppress(OSError):
                os.unlink(f"{self.library}.lock")
            os.close(self._lock)
            self._lock = None
        self._process = None
        _PENDING.discard(self)


def _register(compilation: Compilation) -> None:
    global _ATEXIT_REGISTERED
    _PENDING.add(compilation)
    if not _ATEXIT_REGISTERED:
        atexit.register(abandon_compilations)
        _ATEXIT_REGISTERED = True


def abandon_compilations() -> None:
    """End every compilation of this process (at exit): keep finished libraries, kill running compilers."""
    for compilation in list(_PENDING):
        compilation.abandon()


@contextlib.contextmanager
def quiet_stdout(active: bool = True):
    """Discard what C code prints to stdout inside the block.

    For solver plugins that print on construction regardless of their options
    (the qpOASES banner). CasADi routes its C++ output through Python's
    ``sys.stdout``, other C code writes to file descriptor 1: both are
    diverted, after flushing, so no earlier output is lost or reordered.
    """
    if not active:
        yield
        return
    if sys.stdout is not None:
        sys.stdout.flush()
    try:
        flush_c = ctypes.CDLL(None).fflush
    except (OSError, TypeError, AttributeError):  # no C library handle (Windows)
        def flush_c(_stream):
            return 0
    flush_c(None)
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        flush_c(None)
        os.dup2(saved, 1)
        os.close(saved)
