"""Toolchain of the compiled QP data: C compiler detection, code generation, compile cache.

CasADi writes C code for an SX function; it is compiled once with the system
C compiler into a shared library named after a hash of the serialised
function and kept in :func:`cache_directory`, so a change of the formulation
or of the parameters builds a new library and an unchanged one is loaded
from disk. Without a compiler everything falls back to CasADi's virtual
machine (same results, slower).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import io
import logging
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca

logger = logging.getLogger(__name__)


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


def compile_function(function: ca.Function) -> ca.Function:
    """Compile an SX function to a shared library (cached by content hash) and load it.

    The C code comes from CasADi's code generator; the library name holds a
    hash of the serialised function, so a change in the formulation or the
    parameters builds a new one. Falls back to ``function`` itself (CasADi's
    virtual machine) when no compiler is available or compilation fails.
    """
    cc = compiler()
    if cc is None:
        return function
    digest = hashlib.sha256(function.serialize().encode()).hexdigest()[:20]
    name = f"{function.name()}_{digest}"
    try:
        directory = cache_directory()
        directory.mkdir(parents=True, exist_ok=True)
        library = directory / f"{name}.so"
        if not library.exists():
            logger.info("compiling %s to %s", function.name(), library)
            with tempfile.TemporaryDirectory(dir=directory) as scratch:
                generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
                generator.add(function)
                generator.generate(f"{scratch}{os.sep}")
                built = Path(scratch) / f"{name}.so"
                subprocess.run([cc, "-O1", "-fPIC", "-shared", str(Path(scratch) / f"{name}.c"),
                                "-o", str(built)], check=True, capture_output=True)
                os.replace(built, library)
        return ca.external(function.name(), str(library))
    except (OSError, subprocess.CalledProcessError, RuntimeError) as error:
        logger.warning("cannot compile %s (%s); using CasADi's virtual machine", function.name(), error)
        return function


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
