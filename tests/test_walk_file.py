"""The one walk reader: export/view and the whole-body check report a broken walk alike."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from walk_factory import synthetic_walk

from visiwalk.cli.walk_source import read_walk
from visiwalk.errors import InputError
from visiwalk.walk_file import read_walk_document, walk_footsteps, walk_rows
from visiwalk.wholebody.motion import walk_samples


def _broken(change):
    document = synthetic_walk("nowhere.yaml")
    change(document)
    return document


def _set(key, value):
    return lambda document: document.__setitem__(key, value)


def _step(key, value):
    return lambda document: document["footsteps"][3].__setitem__(key, value)


BROKEN = {
    "com missing": (lambda document: document.pop("com"), "$.com: required key missing"),
    "com not rows": (_set("com", "x"), "$.com: must be a non-empty list of [t, x, y] rows"),
    "com empty": (_set("com", []), "$.com: must be a non-empty list"),
    "com non-finite": (lambda document: document["com"][4].__setitem__(1, float("nan")),
                       "$.com: must be a non-empty list"),
    "com time back": (lambda document: document["com"][5].__setitem__(0, 0.0), "$.com: times must increase"),
    "trunk short rows": (_set("trunk_yaw", [[0.0], [0.1]]),
                         "$.trunk_yaw: must be a non-empty list of [t, yaw]"),
    "footsteps missing": (lambda document: document.pop("footsteps"), "$.footsteps: required key missing"),
    "footsteps not a list": (_set("footsteps", {"a": 1}), "$.footsteps: must be a list of"),
    "footstep without yaw": (lambda document: document["footsteps"][3].pop("yaw"), "$.footsteps[3]: needs"),
    "footstep side": (_step("side", "middle"), "$.footsteps[3].side: 'left' or 'right', got 'middle'"),
    "footstep text x": (_step("x", "east"), "$.footsteps[3]: x, y, yaw, t_start, t_end must be numbers"),
    "footstep infinite": (_step("y", float("inf")), "$.footsteps[3]: non-finite number"),
    "footstep ends first": (_step("t_end", -1.0), "$.footsteps[3]: t_end < t_start"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_every_reader_reports_a_broken_walk_with_the_same_message(tmp_path, case):
    change, expected = BROKEN[case]
    document = _broken(change)
    path = tmp_path / "walk.json"
    path.write_text(json.dumps(document))
    with pytest.raises(InputError) as exported:
        read_walk(path)
    loaded, name = read_walk_document(path, required=())
    with pytest.raises(InputError) as checked:
        walk_samples(loaded, name)
    assert str(exported.value) == str(checked.value)
    assert str(exported.value).startswith(f"{path}: ") and expected in str(exported.value)


def test_file_problems_are_one_line_input_errors(tmp_path):
    with pytest.raises(InputError, match="missing.json: walk file not found"):
        read_walk_document(tmp_path / "missing.json")
    (tmp_path / "text.json").write_text("{footsteps")
    with pytest.raises(InputError, match=r"text.json: not JSON \(line 1"):
        read_walk_document(tmp_path / "text.json")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(InputError, match="list.json: a walk document is a JSON object"):
        read_walk_document(tmp_path / "list.json")
    (tmp_path / "latin.json").write_bytes(b'{"com": "\xe9"}')
    with pytest.raises(InputError, match="latin.json: cannot read the walk file"):
        read_walk_document(tmp_path / "latin.json")
    with pytest.raises(InputError, match=r"<walk>: \$.trunk_yaw: required key missing"):
        read_walk_document({"footsteps": [], "com": []})


def test_a_good_walk_reads_as_written():
    document = synthetic_walk("nowhere.yaml")
    original = copy.deepcopy(document)
    assert read_walk_document(document) == (document, "<walk>")
    np.testing.assert_array_equal(walk_rows(document, "com", 3, "w"), np.asarray(original["com"]))
    np.testing.assert_array_equal(walk_rows(document, "com", 2, "w"), np.asarray(original["com"])[:, :2])
    assert walk_footsteps(document, "w") == original["footsteps"]
    assert document == original
