"""The root package: version, public API, lazy imports, packaging."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import visiwalk

ROOT = Path(__file__).resolve().parents[1]


def test_version_is_the_one_of_pyproject():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert visiwalk.__version__ == project["version"]


@pytest.mark.parametrize("name", [name for name in visiwalk.__all__ if name != "__version__"])
def test_every_public_name_resolves_to_its_defining_object(name):
    value = getattr(visiwalk, name)
    assert value.__name__ == name
    assert name in dir(visiwalk)


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_name"):
        visiwalk.no_such_name  # noqa: B018


def test_errors_form_the_documented_hierarchy():
    from visiwalk import errors

    assert issubclass(errors.MapError, errors.InputError)
    assert issubclass(errors.NoPathError, errors.PlanningError)
    for name in ("InputError", "PlanningError", "SolverError", "WholeBodyError"):
        assert issubclass(getattr(errors, name), errors.VisiwalkError)
    assert not hasattr(errors.VisiwalkError, "exit_code")  # exit codes live in cli/exit_codes.py


def test_exit_code_table():
    from visiwalk.cli.exit_codes import exit_code
    from visiwalk.errors import MapError, NoPathError, SolverError, VisiwalkError

    assert exit_code(MapError("m.yaml", "$.bounds", "bad")) == 2
    assert exit_code(NoPathError("goal invalid")) == 3
    assert exit_code(SolverError("qp")) == 4
    assert exit_code(VisiwalkError("?")) == 1
    assert exit_code(ValueError("bug")) == 1


def imported_modules(code: str) -> set[str]:
    script = f"import sys\n{code}\nprint(' '.join(sorted(sys.modules)))"
    output = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True, text=True,
                            cwd=ROOT).stdout
    return set(output.split())


def test_importing_the_root_or_maps_does_not_drag_in_planner_pg_or_cli():
    for code in ("import visiwalk", "import visiwalk.maps", "import visiwalk.errors"):
        modules = imported_modules(code)
        heavy = {name for name in modules
                 if name.startswith(("visiwalk.planner", "visiwalk.pg", "visiwalk.cli", "casadi", "ompl"))}
        assert not heavy, (code, heavy)


def test_subpackages_import_from_the_repo_root_and_from_elsewhere(tmp_path):
    for folder in (ROOT, tmp_path):
        output = subprocess.run(
            [sys.executable, "-c", "import visiwalk, visiwalk.maps, visiwalk.planner, visiwalk.pg, "
             "visiwalk.cli; print(visiwalk.__file__, visiwalk.maps.__file__)"],
            check=True, capture_output=True, text=True, cwd=folder).stdout
        assert "core" in output.split()[0] or "site-packages" in output.split()[0]


def test_py_typed_marker_ships_with_the_package():
    assert (Path(visiwalk.__file__).parent / "py.typed").is_file()
