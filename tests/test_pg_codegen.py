"""The compile cache of the QP data: background compile, switch mid-walk, locks, failures, no compiler.

Oracles: CasADi's interpreter (the compiled library must give its outputs
bit for bit), the file system (what is in the cache folder while and after a
compiler runs), ``/proc`` (no compiler process left behind).
"""

from __future__ import annotations

import dataclasses
import logging
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from processes import processes_mentioning

from visiwalk.pg import codegen, formulation
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.walk import SimulationSettings, simulate_constant

needs_compiler = pytest.mark.skipif(codegen.compiler() is None, reason="needs a C compiler")


def small_function(name: str = "small") -> ca.Function:
    """A few SX operations of every kind the QP data uses (products, sums, powers, division)."""
    p = ca.SX.sym("p", 4)
    return ca.Function(name, [p], [ca.vertcat(p[0] * p[1] + p[2], (p[3] - p[0]) ** 2 / 3.0),
                                   ca.sqrt(p[1] ** 2 + 1.0) * p[2]])


def evaluate(function: ca.Function, values) -> list[np.ndarray]:
    return [np.array(out).ravel() for out in function(ca.DM(values))]


def slow_compiler(tmp_path: Path, delay: float) -> str:
    """A C compiler that sleeps ``delay`` s first (a shell script calling the real one)."""
    script = tmp_path / "slow-cc"
    script.write_text(f"#!/bin/sh\nsleep {delay}\nexec {codegen.compiler()} \"$@\"\n")
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return str(script)


def eventually_mentioned(text: str, timeout: float = 10.0) -> list[str]:
    """:func:`processes_mentioning` once it is not empty (a child shows its command line after exec)."""
    deadline = time.monotonic() + timeout
    while not (found := processes_mentioning(text)) and time.monotonic() < deadline:
        time.sleep(0.01)
    return found


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("VISIWALK_CACHE_DIR", str(folder))
    monkeypatch.delenv("VISIWALK_COMPILE", raising=False)
    yield folder
    codegen.abandon_compilations()


def test_library_names_are_the_function_name_and_a_20_digit_hash_of_its_serialisation(cache):
    import re

    first = codegen.library_path(small_function("named"))
    assert first.parent == cache
    assert re.fullmatch(r"named_[0-9a-f]{20}\.so", first.name), first.name
    assert codegen.library_path(small_function("named")) == first  # the same function, rebuilt
    p = ca.SX.sym("p", 4)
    other = ca.Function("named", [p], [p[0] * p[1] - p[2], p[3]])  # same name, other operations
    assert codegen.library_path(other) != first


@needs_compiler
def test_a_cache_miss_compiles_in_the_background_and_gives_the_interpreters_results(cache):
    function = small_function()
    compilation = codegen.compile_function(function)
    assert isinstance(compilation, codegen.Compilation)
    assert compilation.function is function
    compiled = compilation.wait()
    assert compiled is not function
    assert compilation.library.exists() and compilation.library.parent == cache
    rng = np.random.default_rng(3)
    for values in rng.normal(size=(20, 4)):
        for mine, reference in zip(evaluate(compiled, values), evaluate(function, values), strict=True):
            np.testing.assert_array_equal(mine, reference)
    assert sorted(path.name for path in cache.iterdir()) == [compilation.library.name]  # no scratch, no lock
    # warm: loaded at once, no compilation object (no compiler process, no thread)
    again = codegen.compile_function(small_function())
    assert isinstance(again, ca.Function) and not isinstance(again, codegen.Compilation)
    assert codegen._PENDING == set()


@needs_compiler
def test_the_library_appears_only_complete(cache, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", slow_compiler(tmp_path, 0.5))
    compilation = codegen.compile_function(small_function("atomic"))
    assert isinstance(compilation, codegen.Compilation)
    compilation.start()
    assert compilation.poll() is None
    assert not compilation.library.exists()  # built in a scratch folder, renamed when complete
    assert Path(f"{compilation.library}.lock").exists()
    compiled = compilation.wait()
    assert compiled is not compilation.function and compilation.library.exists()
    assert not Path(f"{compilation.library}.lock").exists()


@needs_compiler
def test_a_second_user_waits_for_the_lock_holder_and_takes_over_when_it_gives_up(cache, tmp_path,
                                                                                 monkeypatch):
    real = codegen.compiler()
    monkeypatch.setenv("CC", slow_compiler(tmp_path, 30))
    first = codegen.compile_function(small_function("shared"))
    monkeypatch.setenv("CC", real)
    second = codegen.compile_function(small_function("shared"))
    first.start()
    second.start()
    assert first._process is not None and second._process is None  # one compiler for both
    assert second.poll() is None
    first.abandon()  # the holder gives up: its compiler dies, nothing of it stays
    assert first.result is first.function
    assert processes_mentioning(str(cache)) == []
    assert sorted(path.name for path in cache.iterdir()) == []
    compiled = second.wait()  # takes the lock and compiles itself
    assert compiled is not second.function and second.library.exists()


@needs_compiler
def test_abandoning_at_exit_kills_the_compiler_and_leaves_nothing(cache, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", slow_compiler(tmp_path, 30))
    compilation = codegen.compile_function(small_function("abandoned"))
    compilation.start()
    assert eventually_mentioned(str(cache)) != []
    started = time.monotonic()
    codegen.abandon_compilations()
    assert time.monotonic() - started < 10.0  # killed, not waited for (the compiler sleeps 30 s)
    assert compilation.result is compilation.function
    assert processes_mentioning(str(cache)) == []
    assert list(cache.iterdir()) == []
    assert codegen._PENDING == set()


@needs_compiler
def test_a_short_run_starts_no_compiler_and_a_long_one_switches(cache, monkeypatch):
    monkeypatch.setattr(codegen, "POLL_SECONDS", 0.0)
    compilation = codegen.compile_function(small_function("deferred"))
    for _ in range(codegen.START_AFTER_EVALUATIONS - 1):
        assert compilation.poll() is None
    assert not compilation.started and list(cache.iterdir()) == []
    assert codegen._PENDING == set()  # nothing to end at exit
    while (result := compilation.poll()) is None:  # the next poll starts the compiler
        assert compilation.started
        time.sleep(0.01)
    assert result is not compilation.function and compilation.library.exists()


@needs_compiler
def test_the_next_holder_of_the_lock_removes_a_killed_holders_scratch_folder(cache):
    function = small_function("stale")
    library = codegen.library_path(function)
    cache.mkdir()
    stale = cache / f"build-{library.stem.rsplit('_', 1)[-1]}-x1y2z3.tmp"  # a SIGKILLed process's
    stale.mkdir()
    (stale / "half.so").write_bytes(b"\x7fELF")
    other = cache / "build-0123456789abcdef0123-keep.tmp"  # another library's: untouched
    other.mkdir()
    compilation = codegen.compile_function(function)
    assert compilation.wait() is not function
    assert sorted(path.name for path in cache.iterdir()) == sorted([library.name, other.name])


CONCURRENT_USER = """
import logging, os, sys, time
from pathlib import Path
import casadi as ca
import numpy as np
logging.basicConfig(level=logging.INFO, format="%(message)s")
from visiwalk.pg import codegen
p = ca.SX.sym("p", 3)
function = ca.Function("concurrent", [p], [ca.vertcat(p[0] * p[1] - p[2], p[2] / (1.0 + p[0] ** 2))])
barrier = Path(sys.argv[1])  # both processes start together, imports done
(barrier / str(os.getpid())).touch()
while len(list(barrier.iterdir())) < 2:
    time.sleep(0.001)
compiled = codegen.compile_function(function, wait=True)
values = ca.DM([0.3, -1.7, 2.9])
assert compiled is not function
assert np.array_equal(np.array(compiled(values)), np.array(function(values)))
print("ok")
"""


@needs_compiler
def test_two_processes_on_one_fresh_cache_compile_once_and_both_load_the_library(cache, tmp_path,
                                                                                monkeypatch):
    monkeypatch.setenv("CC", slow_compiler(tmp_path, 1.5))  # a window for the other to find the lock
    barrier = tmp_path / "barrier"
    barrier.mkdir()
    users = [subprocess.Popen([sys.executable, "-c", CONCURRENT_USER, barrier], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [user.communicate(timeout=120) for user in users]
    for user, (out, err) in zip(users, outputs, strict=True):
        assert user.returncode == 0 and out.strip() == "ok", err
    logs = "".join(err for _, err in outputs)
    assert logs.count("compiling concurrent") == 1, logs
    assert logs.count("being compiled by another process") == 1, logs
    assert [path.suffix for path in cache.iterdir()] == [".so"]


def test_a_failing_compiler_leaves_the_interpreter_and_no_files(cache, tmp_path, monkeypatch, caplog):
    failing = tmp_path / "failing-cc"
    failing.write_text("#!/bin/sh\necho 'no such luck' >&2\nexit 3\n")
    failing.chmod(failing.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setenv("CC", str(failing))
    function = small_function("failing")
    with caplog.at_level(logging.WARNING, logger="visiwalk.pg.codegen"):
        assert codegen.compile_function(function, wait=True) is function
    assert "no such luck" in caplog.text and "exited with 3" in caplog.text
    assert list(cache.iterdir()) == []


def test_without_a_compiler_the_interpreter_runs_and_says_so(cache, tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(codegen, "_NO_COMPILER_LOGGED", False)
    assert codegen.compiler() is None
    function = small_function("nocc")
    with caplog.at_level(logging.INFO, logger="visiwalk.pg.codegen"):
        assert codegen.compile_function(function) is function
    assert "no C compiler" in caplog.text
    assert not cache.exists()
    result = simulate_constant((0.2, 0.0, 0.0), 1.0)  # the pattern generator runs interpreted
    assert len(result.footsteps) > 2


def test_compile_mode_off_and_foreground(cache, monkeypatch):
    monkeypatch.setenv("VISIWALK_COMPILE", "off")
    function = small_function("modes")
    assert codegen.compile_function(function) is function
    if codegen.compiler() is not None:
        monkeypatch.setenv("VISIWALK_COMPILE", "foreground")
        compiled = codegen.compile_function(function)
        assert isinstance(compiled, ca.Function) and compiled is not function
        assert codegen.library_path(function).exists()


class SwitchAfter:
    """A compilation that is ready at its ``polls``-th poll (the moment of the switch, scripted)."""

    def __init__(self, compiled: ca.Function, polls: int):
        self.compiled = compiled
        self.remaining = polls
        self.switched = False

    def poll(self):
        self.remaining -= 1
        if self.remaining > 0:
            return None
        self.switched = True
        return self.compiled


def walk_arrays(result) -> dict[str, np.ndarray]:
    steps = np.array([[step.pose.x, step.pose.y, step.pose.yaw, step.t_start, step.t_end]
                      for step in result.footsteps])
    return {"footsteps": steps, "com": result.com, "cop": result.cop, "trunk_yaw": result.trunk_yaw}


@needs_compiler
@pytest.mark.parametrize("polls", [2, 37])
def test_a_walk_that_switches_to_compiled_code_midway_equals_a_compiled_one(monkeypatch, polls):
    parameters = WalkingParameters()
    settings = SimulationSettings(parameters=parameters)
    velocity = (0.2, 0.05, 0.15)

    def compiled_code(qp):
        return qp.compilation.wait() if qp.compilation is not None else qp.data

    real_position, real_orientation = formulation.compiled_position_qp, formulation.compiled_orientation_qp
    for build in (real_position, real_orientation):  # the compiled libraries exist before the walks
        compiled_code(build(parameters, settings.solver, True))
    compiled = walk_arrays(simulate_constant(velocity, 4.0, settings=settings))
    interpreted = walk_arrays(simulate_constant(velocity, 4.0,
                                                settings=dataclasses.replace(settings, compiled=False)))
    switches = []

    def switching(real):
        def build(parameters, solver, compiled=True, softened=False, *rest):
            qp = real(parameters, solver, compiled, softened, *rest)
            switch = SwitchAfter(compiled_code(qp), polls)
            switches.append(switch)
            interpreter = real(parameters, solver, False, softened, *rest).data
            return dataclasses.replace(qp, data=interpreter, compilation=switch)
        return build

    monkeypatch.setattr(formulation, "compiled_position_qp", switching(real_position))
    monkeypatch.setattr(formulation, "compiled_orientation_qp", switching(real_orientation))
    midway = walk_arrays(simulate_constant(velocity, 4.0, settings=settings))
    assert len(switches) >= 2 and all(switch.switched for switch in switches[:2])
    for name in compiled:
        np.testing.assert_array_equal(midway[name], compiled[name], err_msg=name)
        np.testing.assert_array_equal(interpreted[name], compiled[name], err_msg=name)


@needs_compiler
def test_a_forked_child_leaves_the_parents_compile_alone_and_waits_for_its_library(cache, tmp_path,
                                                                                 monkeypatch):
    monkeypatch.setenv("CC", slow_compiler(tmp_path, 1.0))
    compilation = codegen.compile_function(small_function("forked"))
    compilation.start()
    parent_process, parent_scratch = compilation._process, compilation._scratch
    parent_lock = os.dup(compilation._lock)  # after a fork both hold the descriptor
    compilation._owner_pid = os.getpid() + 1  # seen from the child of a fork: not its compiler
    compilation._advance(block=False)
    assert compilation._process is None and compilation.result is None  # waits, like a second process
    assert parent_scratch.exists() and parent_process.poll() is None  # the parent's compile goes on
    assert Path(f"{compilation.library}.lock").exists()
    assert parent_process.wait() == 0
    os.replace(parent_scratch / compilation.library.name, compilation.library)  # what the parent does
    os.close(parent_lock)
    assert compilation.wait() is not compilation.function


def test_a_forked_child_does_not_kill_its_parents_compiler(cache, monkeypatch):
    compilation = codegen.Compilation.__new__(codegen.Compilation)
    compilation.result = None
    compilation._owner_pid = os.getpid() + 1  # as seen from a forked child
    compilation._process = None
    compilation.abandon()
    assert compilation.result is None  # untouched: it belongs to the parent
