"""The edges of the ``visiwalk`` command: lazy start-up, usage, version, examples, bad input, signals.

The signal tests run the real console script in a subprocess and send SIGINT
or SIGTERM at chosen moments: during start-up, while OMPL grows a roadmap
(Python callbacks under C++ frames), while the pattern generator compiles its
QP functions, and while ``paper`` fills an output folder it created.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import EXAMPLES, GARCIA, run_cli
from processes import processes_mentioning

import visiwalk
from visiwalk.cli import main as cli_main
from visiwalk.cli.folders import keep_created_folders, prepare_output_folder, remove_created_folders
from visiwalk.errors import InputError

SCRIPT = Path(sys.executable).with_name("visiwalk")
HEAVY = ("scipy", "casadi", "ompl", "shapely", "matplotlib", "numpy", "rich")


def run(capsys, *argv):
    code = cli_main.main([str(item) for item in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# ------------------------------------------------------------------ start-up
def test_help_imports_no_subcommand_and_no_heavy_library():
    probe = (
        "import sys\nfrom visiwalk.cli.main import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        f"print(sorted(name for name in {HEAVY!r} if name in sys.modules))\n"
        "print(sorted(name for name in sys.modules if name.endswith('_command')))\n"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    heavy, commands = result.stdout.strip().splitlines()[-2:]
    assert heavy == "[]" and commands == "[]"


def test_a_subcommand_imports_only_its_own_module():
    probe = (
        "import sys\nfrom visiwalk.cli.main import main\n"
        "try:\n    main(['field', '--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(name for name in sys.modules if name.endswith('_command')))\n"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert result.stdout.strip().splitlines()[-1] == "['visiwalk.cli.field_command']"


def test_the_registry_help_lines_are_the_modules_own():
    parser = cli_main.build_parser("*")
    subparsers = next(action for action in parser._actions if action.dest == "command")
    helps = {choice.dest: choice.help for choice in subparsers._choices_actions}
    assert list(helps) == list(cli_main.COMMANDS)
    for name, entry in cli_main.COMMANDS.items():
        assert helps[name] == entry.help, name


@pytest.mark.parametrize(
    ("argv", "command"),
    [(["plan", "x"], "plan"), (["-v", "walk"], "walk"), (["--quiet", "-v", "map", "list"], "map"),
     (["--help"], None), ([], None), (["frobnicate"], None), (["--", "plan"], None)],
)
def test_requested_command_is_the_first_positional_argument(argv, command):
    assert cli_main.requested_command(argv) == command


# ------------------------------------------------------------------ usage
def test_bare_visiwalk_prints_usage_and_exits_2(capsys):
    code, out, err = run(capsys)
    assert code == 2
    assert "usage: visiwalk" in err and "exit codes:" in err
    for name in cli_main.COMMANDS:
        assert name in err


def test_help_documents_every_exit_code(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0
    epilog = out.split("exit codes:")[1]
    for exit_code in (0, 1, 2, 3, 4, 5, 130, 143):
        assert f"\n  {exit_code} " in epilog


def test_readme_documents_every_exit_code():
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    section = readme.split("## Exit codes")[1].split("\n## ")[0]
    for exit_code in (0, 1, 2, 3, 4, 5, 130, 143):
        assert f"| {exit_code} |" in section


def test_version_is_the_package_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.strip() == f"visiwalk {visiwalk.__version__}"


def test_an_unknown_command_is_one_line_exit_2(capsys):
    code, _, err = run(capsys, "frobnicate")
    assert code == 2 and err.count("\n") == 1 and "invalid choice" in err


# ------------------------------------------------------------------ example maps
def test_map_list_shows_every_shipped_map_with_its_description(capsys):
    code, out, _ = run(capsys, "map", "list")
    assert code == 0
    lines = dict(line.split(None, 1) for line in out.strip().splitlines())
    assert set(lines) == {path.stem for path in EXAMPLES.glob("*.yaml")}
    assert "Section V" in lines["garcia2013"]
    assert all(description.strip() for description in lines.values())


def test_example_names_a_shipped_map_wherever_a_map_is_accepted(capsys, tmp_path):
    code, out, _ = run(capsys, "map", "validate", "--example", "office")
    assert code == 0 and "valid (9 obstacles" in out
    code, out, _ = run(capsys, "map", "show", "--example", "corridor")
    assert code == 0 and "map 'corridor'" in out
    output = tmp_path / "plan.json"
    code, _, _ = run(capsys, "plan", "--example", "garcia2013", "--query", "paper", "-o", output)
    assert code == 0 and json.loads(output.read_text())["map"]["name"] == "garcia2013"


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["map", "validate", "--example", "nope"], "no shipped map 'nope'"),
     (["map", "validate", str(EXAMPLES / "office.yaml"), "--example", "office"], "not both"),
     (["map", "show"], "--example NAME"),
     (["plan", "--query", "paper", "-o", "x.json"], "--example NAME")],
)
def test_bad_map_choices_are_one_line_exit_2(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2 and err.count("\n") == 1 and message in err


# ------------------------------------------------------------------ absurd numbers
def write_map(tmp_path, bounds, landmark=(1.0, 1.0)):
    path = tmp_path / "map.json"
    path.write_text(json.dumps({"schema_version": 1, "bounds": bounds,
                                "landmarks": [{"name": "L", "position": list(landmark)}]}))
    return path


@pytest.mark.parametrize(
    ("bounds", "landmark", "field"),
    [([0.0, 0.0, 10.0, 1e300], (1.0, 1.0), "$.bounds[3]"),
     ([0.0, 0.0, 10.0, 100000.5], (1.0, 1.0), "$.bounds[3]"),
     ([-60000.0, 0.0, 60000.0, 10.0], (1.0, 1.0), "$.bounds"),
     ([0.0, 0.0, 10.0, 10.0], (1.0, -1e6), "$.landmarks[0].position[1]")],
)
def test_absurd_numbers_are_one_line_map_errors_without_warnings(capsys, tmp_path, bounds, landmark, field):
    code, _, err = run(capsys, "map", "validate", write_map(tmp_path, bounds, landmark))
    assert code == 2
    assert err.count("\n") == 1 and field in err
    assert "Warning" not in err


def test_numbers_up_to_the_limit_are_accepted(capsys, tmp_path):
    code, out, err = run(capsys, "map", "validate", write_map(tmp_path, [0.0, 0.0, 10.0, 1e5]))
    assert code == 0 and "valid" in out, err


@pytest.mark.parametrize("option", ["--start", "--goal"])
def test_absurd_poses_are_bad_input(capsys, tmp_path, option):
    poses = {"--start": ["1.5", "4", "0"], "--goal": ["11", "4", "0"]}
    poses[option] = ["1e300", "4", "0"]
    code, _, err = run(capsys, "plan", "--example", "office", "--start", *poses["--start"],
                       "--goal", *poses["--goal"], "-o", tmp_path / "p.json")
    assert code == 2 and err.count("\n") == 1 and option in err


@pytest.mark.parametrize(
    ("start", "goal", "message"),
    [(("4", "6", "0"), ("11", "4", "0"), "bad start pose"),
     (("1.5", "4", "0"), ("11", "40", "0"), "outside the map bounds")],
)
def test_poses_where_the_robot_cannot_stand_exit_2_not_3(capsys, tmp_path, start, goal, message):
    code, _, err = run(capsys, "plan", "--example", "office", "--start", *start, "--goal", *goal,
                       "-o", tmp_path / "p.json")
    assert code == 2 and err.count("\n") == 1 and message in err


# ------------------------------------------------------------------ output folders
def test_a_non_empty_output_folder_needs_force(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "mine.txt").write_text("keep me")
    with pytest.raises(InputError, match="--force"):
        prepare_output_folder(str(folder))
    assert prepare_output_folder(str(folder), force=True) == folder
    assert remove_created_folders() == []  # not created here: never removed
    assert (folder / "mine.txt").read_text() == "keep me"
    empty = tmp_path / "empty"
    empty.mkdir()
    assert prepare_output_folder(str(empty)) == empty


def test_created_folders_are_removed_up_to_the_outermost_created_one(tmp_path):
    folder = tmp_path / "a" / "b" / "c"
    prepare_output_folder(str(folder))
    (folder / "partial.png").write_bytes(b"x")
    assert remove_created_folders() == [tmp_path / "a"]
    assert not (tmp_path / "a").exists() and tmp_path.exists()
    prepare_output_folder(str(folder))
    keep_created_folders()
    assert remove_created_folders() == [] and folder.is_dir()


def test_demo_refuses_a_non_empty_folder_without_force(capsys, tmp_path):
    (tmp_path / "x.txt").write_text("")
    code, _, err = run(capsys, "demo", "-o", tmp_path)
    assert code == 2 and "--force" in err and err.count("\n") == 1
    assert [path.name for path in tmp_path.iterdir()] == ["x.txt"]


def test_a_failing_command_removes_the_folder_it_created(capsys, tmp_path, monkeypatch):
    from visiwalk.cli import paper_command
    from visiwalk.errors import SolverError

    def fail(*args, **kwargs):
        raise SolverError("QP failed for the test")

    monkeypatch.setattr(paper_command, "run_paper", fail)
    folder = tmp_path / "new" / "paper"
    code, _, err = run(capsys, "paper", "-o", folder, "--seeds", "1", "--quiet")
    assert code == 4 and "QP failed" in err
    assert not (tmp_path / "new").exists()


# ------------------------------------------------------------------ warnings and logs
def test_library_warnings_become_one_log_line(capsys):
    import warnings

    cli_main.configure_logging(1)
    try:
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
    finally:
        cli_main.configure_logging(0)
    err = capsys.readouterr().err
    assert "RuntimeWarning: overflow encountered in multiply" in err
    assert "warnings.warn(" not in err  # never the raw warning with its source line


def test_verbose_logs_each_stage_with_its_time(tmp_path):
    result = subprocess.run(
        [str(SCRIPT), "-v", "walk", "--example", "garcia2013", "--query", "paper", "--quiet",
         "-o", str(tmp_path / "w.json")],
        capture_output=True, text=True, timeout=300, env=dict(os.environ, COLUMNS="200"),
    )
    assert result.returncode in (0, 5), result.stderr  # 5: ran, but missed a promise (verification)
    for stage in ("plan: 1 sub-segments", "stage plan:", "heading field:", "stage fields:", "stage walk:",
                  "walk done in"):
        assert stage in result.stderr, stage
    assert "MPC 3 t=" not in result.stderr  # per-iteration detail only with -vv


# ------------------------------------------------------------------ signals
def start(argv, tmp_path, **env):
    return subprocess.Popen([str(SCRIPT), *map(str, argv)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=tmp_path, env=dict(os.environ, **env))


def wait_for(process, marker: str, timeout: float = 120.0) -> list[str]:
    """Read stderr lines until one contains ``marker``; return them."""
    lines = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = process.stderr.readline()
        if not line:
            break
        lines.append(line)
        if marker in line:
            return lines
    process.kill()
    raise AssertionError(f"never saw {marker!r}: {''.join(lines)}")


def finish(process, signum):
    process.send_signal(signum)
    out, err = process.communicate(timeout=120)
    return process.returncode, err


def assert_clean_exit(code, err, signum):
    expected = {signal.SIGINT: 130, signal.SIGTERM: 143}[signum]
    assert code == expected, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("visiwalk: interrupted" if signum == signal.SIGINT else "visiwalk: terminated")
    for noise in ("Traceback", "KeyboardInterrupt", "nanobind", "terminate called", "leaked"):
        assert noise not in err


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_ompl_grows_the_roadmap(tmp_path, signum):
    process = start(["-vv", "plan", "--example", "office", "--query", "diagonal", "--roadmap-size", "60000",
                     "-o", "plan.json"], tmp_path)
    wait_for(process, "roadmap: growing")
    time.sleep(0.3)
    signalled = time.monotonic()
    code, err = finish(process, signum)
    assert_clean_exit(code, err, signum)
    # The growth stops at the signal instead of running to 60000 milestones (~30 s here);
    # a functional bound, generous for a loaded machine.
    assert time.monotonic() - signalled < 10.0
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_casadi_compiles_leaves_no_scratch_files(tmp_path, signum):
    """The C compiler runs in the background while the walk goes on (long enough to be signalled)."""
    cache = tmp_path / "cache"
    work = tmp_path / "work"
    work.mkdir()
    process = start(["-v", "pg", "--vref", "0.2", "0", "0", "--duration", "600", "-o", "pg.json"], work,
                    VISIWALK_CACHE_DIR=str(cache))
    wait_for(process, "compiling")
    time.sleep(0.2)
    deadline = time.monotonic() + 10.0
    while not processes_mentioning(str(cache)) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert processes_mentioning(str(cache)) != []  # the compiler is running
    code, err = finish(process, signum)
    assert_clean_exit(code, err, signum)
    assert list(work.iterdir()) == []
    leftovers = [path.name for path in cache.iterdir() if not path.name.endswith(".so")]
    assert leftovers == []
    assert processes_mentioning(str(cache)) == []  # the compile did not outlive the command


@pytest.mark.parametrize(("workers", "marker"), [("1", "stage fields"), ("2", "local workers started")])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_paper_removes_the_folder_it_created(tmp_path, signum, workers, marker):
    """In this process (``--workers 1``) and on the Dask engine (the default on several CPUs).

    Ten seeds (21 walks, seconds of work after the marker): the signal lands while the
    paper still runs, however fast the walks get (with one seed it could finish first).
    """
    process = start(["-v", "paper", "-o", "new/paper", "--seeds", "10", "--quiet", "--workers", workers],
                    tmp_path)
    wait_for(process, marker)
    assert (tmp_path / "new" / "paper").is_dir()
    code, err = finish(process, signum)
    assert_clean_exit(code, err, signum)
    assert "removed new" in err
    assert list(tmp_path.iterdir()) == []


def catches_sigterm(pid: int) -> bool:
    """Whether the process has a SIGTERM handler (``SigCgt`` of ``/proc/PID/status``, Linux)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    return False


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize(("delay", "signum"), [(0.0, signal.SIGINT), (0.0, signal.SIGTERM),
                                               (0.05, signal.SIGINT), (0.3, signal.SIGTERM)])
def test_a_signal_during_start_up_is_one_line(tmp_path, delay, signum):
    """From the moment visiwalk installs its handlers (before it imports a subcommand)."""
    process = start(["walk", "--example", "office", "--query", "diagonal", "-o", "w.json", "--quiet"],
                    tmp_path)
    deadline = time.monotonic() + 30.0
    while not catches_sigterm(process.pid) and time.monotonic() < deadline:
        time.sleep(0.002)
    time.sleep(delay)
    code, err = finish(process, signum)
    assert_clean_exit(code, err, signum)
    assert list(tmp_path.iterdir()) == []


def test_check_accepts_example_for_its_map(capsys, tmp_path):
    code, _, err = run(capsys, "check", tmp_path / "walk.json", "--example", "nope",
                       "-o", tmp_path / "r.json")
    assert code == 2 and "no shipped map 'nope'" in err and err.count("\n") == 1
    code, _, err = run(capsys, "check", tmp_path / "walk.json", "--example", "office", "--map", "x.yaml",
                       "-o", tmp_path / "r.json")
    assert code == 2 and "not both" in err


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["plan", GARCIA, "--start", 0.5, 2.5, "inf", "--goal", -3, 0, 0], "--start"),
        (["plan", GARCIA, "--start", 0.5, 2.5, 0, "--goal", -3, "inf", 0], "--goal"),
        (["walk", GARCIA, "--start", "nan", 2.5, 0, "--goal", -3, 0, 0], "--start"),
        (["pg", "--vref", 0.2, 0, 0, "--duration", 2, "--start", "nan", 0, 0], "--start"),
    ],
    ids=["plan-start-inf", "plan-goal-inf", "walk-start-nan", "pg-start-nan"],
)
def test_non_finite_poses_exit_2_with_one_line_and_no_file(argv, option, tmp_path, capsys):
    output = tmp_path / "out.json"
    code, _, err = run_cli(capsys, *argv, "-o", output)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and option in err and "finite" in err
    assert not output.exists()


def test_a_closed_stdout_pipe_exits_quietly(tmp_path):
    import subprocess
    import sys

    command = [sys.executable, "-c", "from visiwalk.cli.main import run; run()", "pg", "--vref",
               "0.2", "0", "0", "--duration", "0.5", "-o", str(tmp_path / "pg.json")]
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    child.stdout.close()  # like `| head -0`: the reader is gone before the summary line
    err = child.stderr.read().decode()
    child.stderr.close()
    assert child.wait(timeout=120) == 1
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception ignored" not in err


UNWRITABLE = "/proc/visiwalk-robustness"  # an existing folder nobody may create files in


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["plan", GARCIA, "--query", "paper"], "p.json"),
        (["pg", "--vref", 0.2, 0, 0, "--duration", 0.5], "pg.json"),
        (["field", "--goal", -3, 0, 0, "--landmark", 0, 0, "--fov", 30, "--resolution", 0.2], "f.npz"),
    ],
    ids=["plan", "pg", "field"],
)
def test_an_unwritable_plot_leaves_no_first_file(argv, name, tmp_path, capsys):
    output = tmp_path / name
    code, _, err = run_cli(capsys, *argv, "-o", output, "--plot", f"{UNWRITABLE}.png")
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "cannot write" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["plan", GARCIA, "--query", "paper"], "p.json"),
        (["field", "--goal", -3, 0, 0, "--landmark", 0, 0, "--fov", 30, "--resolution", 0.2], "f.npz"),
    ],
    ids=["plan", "field"],
)
def test_an_unwritable_output_leaves_no_plot(argv, name, tmp_path, capsys):
    plot = tmp_path / "figure.svg"
    code, _, err = run_cli(capsys, *argv, "-o", f"{UNWRITABLE}-{name}", "--plot", plot)
    assert code == 2, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not hasattr(os, "forkpty"), reason="needs a pseudo-terminal")
def test_ctrl_c_typed_in_a_terminal(tmp_path):
    """As a user would: the command runs on a terminal (progress bar shown) and ^C is typed.

    The terminal driver sends SIGINT to the whole foreground process group (a C
    compiler child included); the command must still end with one line, exit
    130, the cursor shown again, and leave nothing behind.
    """
    import select

    pid, master = os.forkpty()
    if pid == 0:  # child: the command, on the pseudo-terminal
        os.chdir(tmp_path)
        os.environ["VISIWALK_CACHE_DIR"] = str(tmp_path / "cache")
        os.execv(str(SCRIPT), [str(SCRIPT), "paper", "-o", "out", "--seeds", "1"])
    output = b""
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and b"paper experiments" not in output:
        ready, _, _ = select.select([master], [], [], 0.5)
        if ready:
            try:
                output += os.read(master, 4096)
            except OSError:
                break
    assert b"paper experiments" in output, output[-400:]  # the progress bar is on screen
    os.write(master, b"\x03")
    while True:
        ready, _, _ = select.select([master], [], [], 30.0)
        if not ready:
            break
        try:
            chunk = os.read(master, 4096)
        except OSError:
            break
        if not chunk:
            break
        output += chunk
    _, status = os.waitpid(pid, 0)
    os.close(master)
    text = output.decode(errors="replace")
    assert os.waitstatus_to_exitcode(status) == 130, text[-400:]
    assert "visiwalk: interrupted (Ctrl-C)" in text and "Traceback" not in text
    assert text.rstrip().endswith("visiwalk: interrupted (Ctrl-C); removed out")
    assert "\x1b[?25h" in text.split("paper experiments")[-1]  # cursor shown again
    assert sorted(path.name for path in tmp_path.iterdir()) in ([], ["cache"])
    # complete cache entries (compiled libraries, heading fields) may stay; nothing else
    cache = tmp_path / "cache"
    leftovers = [path for path in cache.glob("*") if path.suffix != ".so" and path.name != "fields"] \
        + [path for path in cache.glob("fields/*") if path.suffix != ".npz"]
    assert leftovers == []


def test_a_signal_whose_exception_was_swallowed_still_ends_the_command_with_its_code():
    """A SIGTERM raised inside a finaliser is "Exception ignored"; run() must still exit 143."""
    script = (
        "import os, signal, sys\n"
        "from visiwalk.cli import interrupts, main\n"
        "class Swallow:\n"
        "    def __del__(self):\n"
        "        os.kill(os.getpid(), signal.SIGTERM)\n"
        "def fake_main(argv=None):\n"
        "    Swallow()\n"  # the handler's exception is raised in __del__ and ignored
        "    return 0\n"
        "main.main = fake_main\n"
        "main.run()\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert result.returncode == 143, (result.returncode, result.stderr)
    assert result.stderr.strip().splitlines()[-1] == "visiwalk: terminated (SIGTERM)"
