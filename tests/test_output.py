"""visiwalk.output: the one atomic writer (all files or none) and figure rendering."""

from __future__ import annotations

import pytest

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
    """SIGINT sent to the process while the first file is renamed: every file is in place
    when the KeyboardInterrupt arrives (right after the last rename), no temporary is left."""
    import os
    import signal

    from visiwalk import output

    real_replace = os.replace
    calls = []

    def replace_and_interrupt(source, destination):
        if not calls:
            os.kill(os.getpid(), signal.SIGINT)
        calls.append(destination)
        real_replace(source, destination)

    monkeypatch.setattr(output.os, "replace", replace_and_interrupt)
    files = [(tmp_path / f"{name}.json", name.encode()) for name in ("a", "b", "c")]
    with pytest.raises(KeyboardInterrupt):
        output.write_files(files)
    assert len(calls) == 3
    assert sorted(path.name for path in tmp_path.iterdir()) == ["a.json", "b.json", "c.json"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
