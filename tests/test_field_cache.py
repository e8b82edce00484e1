"""Field cache: hits and misses, key sensitivity, corrupt files, two processes sharing a folder."""

from __future__ import annotations

import math
import multiprocessing
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from visiwalk.maps.types import FOV, Pose2D
from visiwalk.planner import field_cache
from visiwalk.planner.field import HeadingField
from visiwalk.planner.field_cache import FieldCache, FieldRequest, cached_field

REQUEST = FieldRequest.make(goal=(-2.0, 0.5, 0.3), fov=FOV(math.radians(45.0)), landmark=(0.1, -0.2),
                            extent=(-3.0, 1.0, -1.5, 2.0), resolution=0.05, lateral_width=0.3)
GRIDS = ("x", "y", "theta", "dtheta_dx", "dtheta_dy", "derivative_valid", "v", "omega", "length",
         "region", "side", "locus_distance", "lateral", "lateral_sign")
SMALL = replace(REQUEST, extent=(-3.0, -2.0, -1.5, -0.5))  # 21 x 21 nodes: fast


def assert_same_field(first: HeadingField, second: HeadingField) -> None:
    for name in GRIDS:
        assert getattr(first, name).dtype == getattr(second, name).dtype, name
        assert np.array_equal(getattr(first, name), getattr(second, name)), name
    for name in ("goal", "landmark", "fov", "resolution", "lateral_width"):
        assert getattr(first, name) == getattr(second, name), name


def _size(request: FieldRequest) -> int:
    field = request.compute()
    return sum(getattr(field, name).nbytes for name in GRIDS)


def test_a_memory_hit_makes_the_field_the_most_recently_used(tmp_path):
    """LRU order by use, not by insertion: A, B, A (hit), C evicts B and keeps A."""
    cache = FieldCache(tmp_path, disk=False, memory_limit=2 * _size(SMALL) + 1)
    a, b, c = (replace(SMALL, lateral_width=width) for width in (0.1, 0.2, 0.3))
    first = cache.get(a)
    cache.get(b)
    assert cache.get(a) is first and cache.stats.memory_hits == 1
    cache.get(c)  # over the bound: the least recently used is b
    assert cache.get(a) is first and cache.stats.memory_hits == 2
    cache.get(b)
    assert cache.stats.misses == 4


def test_a_field_larger_than_the_memory_bound_is_not_kept_and_evicts_nothing(tmp_path):
    large = replace(REQUEST, extent=(-3.0, -1.0, -1.5, 0.5))  # 41 x 41 nodes
    cache = FieldCache(tmp_path, disk=False, memory_limit=_size(SMALL) + 1)
    kept = cache.get(SMALL)
    cache.get(large)
    cache.get(large)
    assert cache.stats.misses == 3  # the large field is never remembered
    assert cache.get(SMALL) is kept and cache.stats.memory_hits == 1


def test_the_code_version_hashes_every_module_the_field_values_come_from():
    """Static import closure of the field module: each module that computes part of a field is in
    FIELD_MODULES (only error types, the atomic writer and signal handling are exempt)."""
    import ast
    import importlib.util

    seen, todo = set(), ["visiwalk.planner.field"]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        tree = ast.parse(Path(importlib.util.find_spec(name).origin).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("visiwalk."):
                todo.append(node.module)
    exempt = {"visiwalk.errors", "visiwalk.output", "visiwalk.signals"}
    assert {"visiwalk.planner.synthesis", "visiwalk.planner.canonical"} <= seen
    assert seen - exempt <= set(field_cache.FIELD_MODULES)


def test_miss_then_memory_hit_then_disk_hit_in_a_new_cache(tmp_path):
    cache = FieldCache(tmp_path)
    first = cache.get(REQUEST)
    assert (cache.stats.misses, cache.stats.memory_hits, cache.stats.disk_hits) == (1, 0, 0)
    assert cache.get(REQUEST) is first
    assert cache.stats.memory_hits == 1
    assert [path.name for path in tmp_path.iterdir()] == [f"{REQUEST.key()}.npz"]
    other = FieldCache(tmp_path)  # another process: empty memory, same folder
    loaded = other.get(REQUEST)
    assert (other.stats.misses, other.stats.disk_hits) == (0, 1)
    assert_same_field(loaded, REQUEST.compute())
    assert not loaded.theta.flags.writeable  # shared fields are read-only


def test_cached_field_equals_a_fresh_computation_and_uses_the_environment_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("VISIWALK_CACHE_DIR", str(tmp_path))
    cache = FieldCache()
    field = cached_field(goal=(-2.0, 0.5, 0.3), fov=FOV(math.radians(45.0)), landmark=(0.1, -0.2),
                         extent=(-3.0, 1.0, -1.5, 2.0), resolution=0.05, lateral_width=0.3, cache=cache)
    assert_same_field(field, HeadingField.compute(goal=(-2.0, 0.5, 0.3), fov=FOV(math.radians(45.0)),
                                                  landmark=(0.1, -0.2), extent=(-3.0, 1.0, -1.5, 2.0),
                                                  resolution=0.05, lateral_width=0.3))
    assert (tmp_path / "fields" / f"{REQUEST.key()}.npz").exists()


@pytest.mark.parametrize("change", [
    {"goal": Pose2D(-2.0 + 1e-12, 0.5, 0.3)},
    {"goal": Pose2D(-2.0, 0.5 - 1e-12, 0.3)},
    {"goal": Pose2D(-2.0, 0.5, 0.3 + 1e-12)},
    {"landmark": (0.1 + 1e-12, -0.2)},
    {"landmark": (0.1, -0.2 - 1e-12)},
    {"fov": FOV(math.radians(45.0) + 1e-12)},
    {"extent": (-3.0 - 1e-12, 1.0, -1.5, 2.0)},
    {"extent": (-3.0, 1.0 + 1e-12, -1.5, 2.0)},
    {"extent": (-3.0, 1.0, -1.5 + 1e-12, 2.0)},
    {"extent": (-3.0, 1.0, -1.5, 2.0 - 1e-12)},
    {"resolution": 0.05 + 1e-15},
    {"lateral_width": 0.3 + 1e-15},
], ids=lambda change: next(iter(change)))
def test_key_changes_with_every_input(change):
    assert replace(REQUEST, **change).key() != REQUEST.key()
    assert FieldRequest.make(**{**REQUEST.__dict__, **change}).key() == replace(REQUEST, **change).key()


def test_key_changes_with_the_code_version(monkeypatch):
    before = REQUEST.key()
    monkeypatch.setattr(field_cache, "_code_version", "another-version")
    assert REQUEST.key() != before


def test_key_does_not_depend_on_the_argument_types():
    same = FieldRequest.make(goal=[-2, 0.5, 0.3], fov=FOV(math.radians(45.0)), landmark=np.array([0.1, -0.2]),
                             extent=[-3, 1, -1.5, 2], resolution=0.05, lateral_width=0.3)
    assert same.key() == REQUEST.key()


@pytest.mark.parametrize("content", [b"", b"garbage", b"PK\x03\x04 truncated zip"])
def test_a_corrupt_file_is_ignored_recomputed_and_replaced(tmp_path, content):
    path = FieldCache(tmp_path).path(REQUEST)
    path.write_bytes(content)
    cache = FieldCache(tmp_path)
    field = cache.get(REQUEST)
    assert (cache.stats.corrupt, cache.stats.misses, cache.stats.disk_hits) == (1, 1, 0)
    assert_same_field(field, REQUEST.compute())
    fresh = FieldCache(tmp_path)
    fresh.get(REQUEST)
    assert fresh.stats.disk_hits == 1  # the file was rewritten whole


def test_memory_limit_evicts_the_least_recently_used(tmp_path):
    cache = FieldCache(tmp_path, disk=False, memory_limit=2 * _size(REQUEST) + 1)
    requests = [replace(REQUEST, lateral_width=width) for width in (0.1, 0.2, 0.3)]
    for request in requests:
        cache.get(request)
    cache.get(requests[0])  # evicted by the third
    assert cache.stats.misses == 4 and cache.stats.memory_hits == 0
    cache.get(requests[2])
    assert cache.stats.memory_hits == 1
    assert list(tmp_path.iterdir()) == []  # disk=False writes nothing


def _worker(directory: str, queue) -> None:
    cache = FieldCache(directory)
    field = cache.get(REQUEST)
    queue.put((cache.stats.misses + cache.stats.disk_hits, float(np.nansum(field.length)),
               int(field.lateral.sum())))


def test_two_processes_share_one_folder(tmp_path):
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    workers = [context.Process(target=_worker, args=(str(tmp_path), queue)) for _ in range(2)]
    for worker in workers:
        worker.start()
    results = [queue.get(timeout=120) for _ in workers]
    for worker in workers:
        worker.join(timeout=60)
        assert worker.exitcode == 0
    field = REQUEST.compute()
    expected = (1, float(np.nansum(field.length)), int(field.lateral.sum()))
    assert results == [expected, expected]
    assert sorted(path.name for path in tmp_path.iterdir()) == [f"{REQUEST.key()}.npz"]  # no temp left
    cache = FieldCache(tmp_path)
    assert_same_field(cache.get(REQUEST), field)
    assert cache.stats.disk_hits == 1


def test_every_shared_array_is_read_only_and_clearing_memory_falls_back_to_disk(tmp_path):
    cache = FieldCache(tmp_path)
    field = cache.get(SMALL)
    for name in GRIDS:
        assert not getattr(field, name).flags.writeable, name
    cache.clear_memory()
    again = cache.get(SMALL)
    assert (cache.stats.misses, cache.stats.memory_hits, cache.stats.disk_hits) == (1, 0, 1)
    assert cache.stats.corrupt == 0  # neither the first miss nor the disk hit found a bad file
    assert again is not field
    assert_same_field(again, field)
    assert cache.get(SMALL) is again and cache.stats.memory_hits == 1


def test_an_unwritable_cache_folder_does_not_fail_and_the_home_folder_is_the_default(tmp_path, monkeypatch):
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder")
    cache = FieldCache(blocker / "fields")  # mkdir fails: the field is still returned
    field = cache.get(SMALL)
    assert cache.stats.misses == 1 and field.x.size == 21 and blocker.read_text() == "not a folder"
    monkeypatch.delenv("VISIWALK_CACHE_DIR", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert field_cache.default_directory() == tmp_path / "home" / ".cache" / "visiwalk" / "fields"
    monkeypatch.setenv("VISIWALK_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert FieldCache().directory == tmp_path / "elsewhere" / "fields"
    assert FieldCache().path(SMALL) == tmp_path / "elsewhere" / "fields" / f"{SMALL.key()}.npz"


@pytest.mark.parametrize("change", [
    {"goal": Pose2D(-2.0, 0.5, 0.4)},
    {"landmark": (0.1, -0.3)},
    {"fov": FOV(math.radians(50.0))},
    {"extent": (-3.1, -2.1, -1.5, -0.5)},
    {"extent": (-3.0, -2.0, -1.4, -0.4)},
    {"extent": (-3.0, -1.5, -1.5, -0.5)},
    {"extent": (-3.0, -2.0, -1.5, -0.3)},
    {"resolution": 0.1},
    {"lateral_width": 0.5},
])
def test_a_file_computed_for_any_other_input_is_not_taken_for_the_request(tmp_path, change):
    other = replace(SMALL, **change)
    FieldCache(tmp_path).get(other)
    os.replace(FieldCache(tmp_path).path(other), FieldCache(tmp_path).path(SMALL))
    cache = FieldCache(tmp_path)
    field = cache.get(SMALL)
    assert (cache.stats.corrupt, cache.stats.misses, cache.stats.disk_hits) == (1, 1, 0)
    assert_same_field(field, SMALL.compute())
