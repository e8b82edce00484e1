"""visiwalk.output: the one atomic writer (all files or none) and figure rendering."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

UNWRITABLE = "/proc/visiwalk-output"  # an existing folder nobody may create files in


def test_write_files_writes_every_file_with_the_usual_mode(tmp_path):
    import os

    from visiwalk.output import write_files

    (tmp_path / "b.bin").write_bytes(b"old")
    write_files([(tmp_path / "a.json", b"{}\n"), (str(tmp_path / "b.bin"), b"\x00\x01")])
    assert (tmp_path / "a.json").read_bytes() == b"{}\n"
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o666 & ~mask
    assert sorted(path.name for path in tmp_path.iterdir()) == ["a.json", "b.bin"]


def test_write_files_touches_nothing_when_one_file_fails(tmp_path):
    from visiwalk.errors import InputError
    from visiwalk.output import write_files

    (tmp_path / "keep.json").write_bytes(b"old")
    for failing in (f"{UNWRITABLE}.png", tmp_path / "missing" / "x.png"):
        with pytest.raises(InputError):
            write_files([(tmp_path / "keep.json", b"new"), (tmp_path / "new.npz", b"data"),
                              (failing, b"png")])
        assert sorted(path.name for path in tmp_path.iterdir()) == ["keep.json"]
        assert (tmp_path / "keep.json").read_bytes() == b"old"


def test_write_files_writes_each_temporary_as_its_pair_comes_and_renames_after_the_last(tmp_path):
    """A lazy iterator of pairs: the first temporaries exist (and no destination) before the last pair
    is produced; a pair that fails to come (the iterator raises) leaves nothing behind."""
    from visiwalk.output import write_files

    seen = []

    def pairs(fail: bool):
        yield tmp_path / "a.json", b"a"
        yield tmp_path / "b.json", b"b"
        seen.append(sorted(path.name for path in tmp_path.iterdir()))
        if fail:
            raise RuntimeError("the figure could not be drawn")
        yield tmp_path / "c.png", b"c"

    with pytest.raises(RuntimeError, match="could not be drawn"):
        write_files(pairs(fail=True))
    assert list(tmp_path.iterdir()) == []
    write_files(pairs(fail=False))
    for names in seen:
        assert len(names) == 2 and all(name.startswith((".a.json.", ".b.json.")) for name in names), names
    assert sorted(path.name for path in tmp_path.iterdir()) == ["a.json", "b.json", "c.png"]
    assert (tmp_path / "c.png").read_bytes() == b"c"


def test_figure_bytes_follows_the_suffix():
    from matplotlib.figure import Figure

    from visiwalk.errors import InputError
    from visiwalk.output import figure_bytes

    figure = Figure()
    figure.add_subplot().plot([0, 1], [1, 0])
    assert figure_bytes(figure, "x.PNG").startswith(b"\x89PNG")
    assert figure_bytes(figure, "x.pdf").startswith(b"%PDF")
    assert b"<svg" in figure_bytes(figure, "x.svg")
    with pytest.raises(InputError):
        figure_bytes(figure, "x.jpg")


def test_ctrl_c_during_the_renames_still_writes_all_files(tmp_path, monkeypatch):
    """SIGINT raised while the first file is renamed: every file is in place when the
    KeyboardInterrupt arrives (right after the last rename), no temporary is left.

    ``signal.raise_signal`` delivers it to this (the main) thread at once; ``os.kill`` to the
    process may land on another thread left by an earlier test, and the main thread then
    runs the handler some bytecodes later (seen failing once under load)."""
    import os
    import signal

    from visiwalk import output

    real_replace = os.replace
    calls = []

    def replace_and_interrupt(source, destination):
        if not calls:
            signal.raise_signal(signal.SIGINT)
        calls.append(destination)
        real_replace(source, destination)

    monkeypatch.setattr(output.os, "replace", replace_and_interrupt)
    files = [(tmp_path / f"{name}.json", name.encode()) for name in ("a", "b", "c")]
    with pytest.raises(KeyboardInterrupt):
        output.write_files(files)
    assert len(calls) == 3
    assert sorted(path.name for path in tmp_path.iterdir()) == ["a.json", "b.json", "c.json"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


# ---------------------------------------------------------------- json_bytes

_SCALARS = (st.none() | st.booleans() | st.integers(-2**63, 2**63 - 1)
            | st.floats(allow_nan=False, allow_infinity=False) | st.text(max_size=8))
_DOCUMENTS = st.recursive(_SCALARS, lambda children: st.lists(children, max_size=6)
                          | st.dictionaries(st.text(max_size=6), children, max_size=6), max_leaves=40)


def _exact(node):
    """A JSON document with every float as its exact bits (so -0.0 and 0.0 differ)."""
    if isinstance(node, float):
        return ("float", node.hex())
    if isinstance(node, dict):
        return {key: _exact(value) for key, value in node.items()}
    if isinstance(node, list | tuple):
        return [_exact(value) for value in node]
    return node


@given(_DOCUMENTS)
def test_json_bytes_reads_back_as_the_same_document_to_the_last_bit(document):
    import json

    from visiwalk.output import json_bytes

    data = json_bytes(document)
    assert data.endswith(b"\n")
    assert _exact(json.loads(data)) == _exact(document)
    # the same document as the standard library's indented text
    assert _exact(json.loads(data)) == _exact(json.loads(json.dumps(document, indent=1)))


@given(_DOCUMENTS, st.sampled_from([float("nan"), float("inf"), float("-inf")]), st.integers(0, 10**6))
def test_json_bytes_refuses_a_non_finite_number_anywhere_and_names_it(document, bad, where):
    """NaN / infinity put at a random place (a list item, a dict value or the whole document)."""
    from visiwalk.output import json_bytes

    containers = []

    def collect(node, path):
        if isinstance(node, list):
            containers.append((node, path))
            for index, value in enumerate(node):
                collect(value, f"{path}[{index}]")
        elif isinstance(node, dict):
            containers.append((node, path))
            for key, value in node.items():
                collect(value, f"{path}.{key}")

    collect(document, "$")
    if not containers:
        document, path = bad, "$"
    else:
        node, path = containers[where % len(containers)]
        if isinstance(node, list):
            node.append(bad)
            path = f"{path}[{len(node) - 1}]"
        else:
            key = "\u2603" * (1 + max((len(key) for key in node), default=0))  # a new key
            node[key] = bad
            path = f"{path}.{key}"
    with pytest.raises(ValueError, match="non-finite number at") as raised:
        json_bytes(document)
    assert str(raised.value).endswith(f"at {path}")  # the only one


def test_json_bytes_takes_what_the_standard_library_takes():
    """numpy scalars, non-string keys, big integers: the standard library's rendering, same layout."""
    import json

    import numpy as np

    from visiwalk.output import json_bytes

    document = {"a": np.float64(0.1), 2: [1, 2**70], "c": (1.5, -0.0)}
    data = json_bytes(document)
    assert json.loads(data) == {"a": 0.1, "2": [1, 2**70], "c": [1.5, -0.0]}
    assert data == (json.dumps(document, indent=2) + "\n").encode()
    assert json_bytes({"x": [1, 2]}) == b'{\n  "x": [\n    1,\n    2\n  ]\n}\n'
    with pytest.raises(ValueError):
        json_bytes({"a": np.float64("nan")})
    with pytest.raises(TypeError):
        json_bytes({"a": object()})
    with pytest.raises(ValueError, match=r"at \$\.b\[1\]"):
        json_bytes({"a": [1e308, 1e308], "b": [None, float("inf")]})  # a sum that overflows is no NaN
