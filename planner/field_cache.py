"""Heading fields computed once: a cache in memory and on disk, shared by processes.

A heading field depends only on its goal pose, landmark, FOV, extent,
resolution and lateral band width, and on the code that computes it. The
cache key is a SHA-256 of exactly these (floats by their exact hexadecimal
form) plus :func:`code_version`, a hash of the source of the modules the
field is computed from, so editing the synthesis invalidates every entry.

Disk layout: ``<cache>/fields/<key>.npz`` (uncompressed: loading is ~20x
faster than computing, compressing would cost as much as computing), where
``<cache>`` is ``$VISIWALK_CACHE_DIR`` or ``~/.cache/visiwalk``. Files are
written to a temporary file in the same folder and renamed (``os.replace``),
so concurrent workers never see a partial file; two workers computing the
same field both write the same content. A file that cannot be read, or whose
metadata does not match its key, is ignored, recomputed and overwritten.

Fields returned by the cache are shared: their arrays are read-only.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import logging
import os
import tempfile
import threading
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from visiwalk.errors import InputError
from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner.field import _GRID_NAMES, HeadingField, node_count

logger = logging.getLogger(__name__)

#: Modules whose source determines a field's content (hashed into every key).
FIELD_MODULES = (
    "visiwalk.planner.field",
    "visiwalk.planner.synthesis",
    "visiwalk.planner.canonical",
    "visiwalk.planner.partition",
    "visiwalk.planner.primitives",
    "visiwalk.maps.types",
)
#: Default bound of the in-memory cache, bytes of field arrays.
MEMORY_LIMIT_BYTES = 512 * 2**20

_code_version: str | None = None


def code_version() -> str:
    """Hash of the source of :data:`FIELD_MODULES` and the numpy version (computed once)."""
    global _code_version
    if _code_version is None:
        digest = hashlib.sha256(f"numpy {np.__version__}".encode())
        for name in FIELD_MODULES:
            spec = importlib.util.find_spec(name)
            origin = spec.origin if spec is not None else None
            digest.update(name.encode())
            digest.update(Path(origin).read_bytes() if origin else b"?")
        _code_version = digest.hexdigest()[:16]
    return _code_version


def default_directory() -> Path:
    """``$VISIWALK_CACHE_DIR/fields``, else ``~/.cache/visiwalk/fields``."""
    configured = os.environ.get("VISIWALK_CACHE_DIR")
    base = Path(configured) if configured else Path.home() / ".cache" / "visiwalk"
    return base / "fields"


@dataclass(frozen=True)
class FieldRequest:
    """Everything a heading field depends on, normalised as :meth:`HeadingField.compute` does.

    Attributes:
        goal: Goal pose (its yaw is stored in the field, so it is part of the key).
        landmark: Landmark (x, y), in m.
        fov: Field of view.
        extent: ``(xmin, xmax, ymin, ymax)``, in m.
        resolution: Grid step, in m.
        lateral_width: Full width of the lateral band, in m.
    """

    goal: Pose2D
    landmark: tuple[float, float]
    fov: FOV
    extent: tuple[float, float, float, float]
    resolution: float
    lateral_width: float

    @classmethod
    def make(cls, goal, fov: FOV, landmark=(0.0, 0.0), extent=(-5.0, 5.0, -5.0, 5.0),
             resolution: float = 0.02, lateral_width: float = 0.3) -> FieldRequest:
        """Normalise the arguments of :meth:`HeadingField.compute` (same defaults)."""
        goal_pose = goal if isinstance(goal, Pose2D) else Pose2D.from_sequence(goal)
        return cls(goal_pose, (float(landmark[0]), float(landmark[1])), fov,
                   tuple(float(value) for value in extent), float(resolution), float(lateral_width))

    def key(self) -> str:
        """Cache key: SHA-256 of the exact inputs and :func:`code_version` (hex, 32 chars)."""
        numbers = [*self.goal.as_array().tolist(), *self.landmark, self.fov.half_angle, *self.extent,
                   self.resolution, self.lateral_width]
        text = json.dumps({"inputs": [float(value).hex() for value in numbers],
                           "code": code_version()})
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def compute(self) -> HeadingField:
        """Compute the field (no cache)."""
        return HeadingField.compute(goal=self.goal, fov=self.fov, landmark=self.landmark,
                                    extent=self.extent, resolution=self.resolution,
                                    lateral_width=self.lateral_width)

    def matches(self, field: HeadingField) -> bool:
        """Whether a field read from disk was computed for this request (inputs and node counts)."""
        xmin, xmax, ymin, ymax = self.extent
        count_x, count_y = node_count(xmin, xmax, self.resolution), node_count(ymin, ymax, self.resolution)
        return (field.goal == self.goal and field.landmark == self.landmark and field.fov == self.fov
                and field.resolution == self.resolution and field.lateral_width == self.lateral_width
                and field.x.size == count_x and field.y.size == count_y
                and float(field.x[0]) == xmin and float(field.y[0]) == ymin)


@dataclass
class CacheStats:
    """Counters of a :class:`FieldCache` (this process only)."""

    memory_hits: int = 0
    disk_hits: int = 0
    misses: int = 0
    corrupt: int = 0


class FieldCache:
    """Heading fields by :meth:`FieldRequest.key`, in memory (LRU) and on disk.

    Args:
        directory: Folder of the disk cache; None uses :func:`default_directory`
            at each access (so ``VISIWALK_CACHE_DIR`` may change).
        disk: Use the disk cache at all.
        memory_limit: Bound of the in-memory cache, bytes of field arrays
            (0 disables it).
    """

    def __init__(self, directory: str | os.PathLike | None = None, *, disk: bool = True,
                 memory_limit: int = MEMORY_LIMIT_BYTES) -> None:
        self._directory = None if directory is None else Path(directory)
        self.disk = disk
        self.memory_limit = memory_limit
        self.stats = CacheStats()
        self._memory: OrderedDict[str, HeadingField] = OrderedDict()
        self._memory_bytes = 0
        self._lock = threading.Lock()

    @property
    def directory(self) -> Path:
        """The disk cache folder."""
        return self._directory if self._directory is not None else default_directory()

    def path(self, request: FieldRequest) -> Path:
        """File of a request in the disk cache."""
        return self.directory / f"{request.key()}.npz"

    def get(self, request: FieldRequest) -> HeadingField:
        """The field of ``request``: from memory, else from disk, else computed and stored."""
        key = request.key()
        with self._lock:
            field = self._memory.get(key)
            if field is not None:
                self._memory.move_to_end(key)
                self.stats.memory_hits += 1
                _log_hit(field, "memory")
                return field
        field = self._read(request, key) if self.disk else None
        if field is not None:
            _log_hit(field, "disk")
        if field is None:
            field = _read_only(request.compute())
            self.stats.misses += 1
            if self.disk:
                self._write(key, field)
        with self._lock:
            self._remember(key, field)
        return field

    def clear_memory(self) -> None:
        """Forget the in-memory fields (the disk cache stays)."""
        with self._lock:
            self._memory.clear()
            self._memory_bytes = 0

    def _remember(self, key: str, field: HeadingField) -> None:
        size = _nbytes(field)
        if size > self.memory_limit or key in self._memory:
            return
        self._memory[key] = field
        self._memory_bytes += size
        while self._memory_bytes > self.memory_limit:
            _, old = self._memory.popitem(last=False)
            self._memory_bytes -= _nbytes(old)

    def _read(self, request: FieldRequest, key: str) -> HeadingField | None:
        path = self.directory / f"{key}.npz"
        if not path.exists():
            return None
        try:
            field = HeadingField.load(path)
        except (InputError, OSError, ValueError, KeyError, EOFError) as error:
            logger.warning("ignoring unreadable cached field %s (%s)", path, error)
            self.stats.corrupt += 1
            return None
        if not request.matches(field):
            logger.warning("ignoring cached field %s: it was computed for other inputs", path)
            self.stats.corrupt += 1
            return None
        self.stats.disk_hits += 1
        return _read_only(field)

    def _write(self, key: str, field: HeadingField) -> None:
        directory = self.directory
        try:
            directory.mkdir(parents=True, exist_ok=True)
            handle, temporary = tempfile.mkstemp(prefix=f".{key}.", suffix=".tmp", dir=directory)
            try:
                with os.fdopen(handle, "wb") as stream:
                    np.savez(stream, **field._arrays())
                os.replace(temporary, directory / f"{key}.npz")
            except BaseException:
                with contextlib.suppress(OSError):
                    os.unlink(temporary)
                raise
        except OSError as error:  # a read-only or full disk must not fail the walk
            logger.warning("cannot write the field cache in %s (%s)", directory, error)


def _log_hit(field: HeadingField, where: str) -> None:
    logger.info("heading field: goal (%.3f, %.3f), %d x %d nodes at %.3f m, from the %s cache",
                field.goal.x, field.goal.y, field.x.size, field.y.size, field.resolution, where)


def _read_only(field: HeadingField) -> HeadingField:
    for name in (*_GRID_NAMES, "x", "y"):
        getattr(field, name).setflags(write=False)
    return field


def _nbytes(field: HeadingField) -> int:
    return sum(getattr(field, name).nbytes for name in (*_GRID_NAMES, "x", "y"))


_default_cache: FieldCache | None = None


def default_cache() -> FieldCache:
    """The process-wide cache (memory + ``$VISIWALK_CACHE_DIR/fields``)."""
    global _default_cache
    if _default_cache is None:
        _default_cache = FieldCache()
    return _default_cache


def cached_field(goal, fov: FOV, landmark=(0.0, 0.0), extent=(-5.0, 5.0, -5.0, 5.0),
                 resolution: float = 0.02, lateral_width: float = 0.3, *,
                 cache: FieldCache | None = None) -> HeadingField:
    """:meth:`HeadingField.compute` through a cache (the process-wide one by default).

    Args:
        goal: Goal ``(x, y)``, ``(x, y, yaw)`` or :class:`Pose2D`.
        fov: Field of view.
        landmark: Landmark (x, y), in m.
        extent: ``(xmin, xmax, ymin, ymax)``, in m.
        resolution: Grid step, in m.
        lateral_width: Full width of the lateral band, in m.
        cache: The cache to use; None for :func:`default_cache`.

    Returns:
        The field (shared: its arrays are read-only).

    Raises:
        ValueError: As :meth:`HeadingField.compute`.
    """
    request = FieldRequest.make(goal, fov, landmark, extent, resolution, lateral_width)
    return (cache or default_cache()).get(request)


__all__ = ["CacheStats", "FieldCache", "FieldRequest", "cached_field", "code_version",
           "default_cache", "default_directory"]
