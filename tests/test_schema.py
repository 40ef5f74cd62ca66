"""Input files: what cannot be read says why and where; a value that does not fit its
schema names the file, the line and the key."""

from __future__ import annotations

import pytest

from vsurgery.errors import InputError
from vsurgery.plugins.types import Parameter, vector
from vsurgery.schema import read_json, read_toml

PLAN = """\
# a plan
name = "dorsal"
anatomy = "wrist"
[checks]
impingement_max_deg = 40.0

[[steps]]
step = "excise"
bone = "scaphoid"

[[steps]]
step = "place_implant"
placement = { origin = [1, 2, 3] }
[steps.parameters]
diameter = 17.0
"quoted key" = 1
"""

SCHEMA = Parameter(
    name="file",
    type=dict,
    fields=(
        Parameter(name="name", type=str),
        Parameter(name="anatomy", type=str, required=True),
        Parameter(
            name="checks", type=dict, fields=(Parameter(name="impingement_max_deg", unit="deg"),)
        ),
        Parameter(name="steps", type=list, each=Parameter(name="step", type=dict)),
    ),
)


def test_every_key_of_a_toml_file_has_its_line(tmp_path):
    (tmp_path / "plan.toml").write_text(PLAN)
    plan = read_toml(tmp_path / "plan.toml", "plan")
    assert plan.line(("name",)) == 2
    assert plan.line(("checks", "impingement_max_deg")) == 5
    assert plan.line(("steps", 0)) == 7  # the [[steps]] header of the first step
    assert plan.line(("steps", 1, "step")) == 12
    assert plan.line(("steps", 1, "parameters", "diameter")) == 15
    assert plan.line(("steps", 1, "parameters", "quoted key")) == 16
    # Inside an inline table: the line of the key that holds it.
    assert plan.line(("steps", 1, "placement", "origin")) == 13
    assert plan.where(("steps", 1, "step")).endswith("plan.toml, line 12")


def test_every_key_and_item_of_a_json_file_has_its_line(tmp_path):
    (tmp_path / "a.json").write_text(
        '{\n "bones": {\n  "lunate": {"file": "lunate.stl",\n   "points": {"tip": [1,\n'
        ' 2, 3]}}\n },\n "joints": [1, {"name": "x"}]\n}\n'
    )
    record = read_json(tmp_path / "a.json", "import record")
    assert record.line(("bones", "lunate", "file")) == 3
    assert record.line(("bones", "lunate", "points", "tip", 1)) == 5
    assert record.line(("joints", 1, "name")) == 7


def test_values_that_do_not_fit_name_file_line_and_key(tmp_path):
    (tmp_path / "plan.toml").write_text(
        'anatomy = 3\ncolour = "blue"\n[checks]\nimpingement_max_deg = "forty"\n'
    )
    plan = read_toml(tmp_path / "plan.toml", "plan")
    with pytest.raises(InputError) as caught:
        plan.check(SCHEMA)
    message = str(caught.value)
    assert message.startswith(f"plan {tmp_path / 'plan.toml'}, line 2: colour is not a known key")
    assert "; line 1: anatomy is 3; expected text" in message
    assert "; line 4: checks.impingement_max_deg is 'forty'; expected a number in deg" in message
    assert caught.value.key == ("colour",)


def test_a_long_list_of_problems_is_cut_short(tmp_path):
    schema = Parameter(name="f", type=dict, each=vector("point"))
    (tmp_path / "points.json").write_text(
        "{" + ", ".join(f'"p{i}": [{i}]' for i in range(6)) + "}"
    )
    with pytest.raises(
        InputError, match=r"line 1: p2 is \[2\]; expected 3 numbers in mm; and 3 more$"
    ):
        read_json(tmp_path / "points.json", "points").check(schema)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b'name = "caf\xe9"\n', r"line 1: not UTF-8 text \(byte 0xe9 at column 12\); save"),
        (b"a = 1\nb = = 2\nc = 3\n", r"line 2: not valid TOML: Invalid value \(column 5\)$"),
        (b"a = 1\nb = [\n", r"line 2: not valid TOML: Invalid value at the end of the file$"),
        (b"a = 1\na = 2\n", r"line 2: not valid TOML: Cannot overwrite a value \(column 6\)$"),
    ],
)
def test_a_toml_file_that_cannot_be_read_says_why(tmp_path, content, message):
    (tmp_path / "bad.toml").write_bytes(content)
    with pytest.raises(InputError, match=message):
        read_toml(tmp_path / "bad.toml", "plan")


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b'{"a.stl": "lunate",}', r"line 1: not valid JSON: Expecting property name .*column 20"),
        (b'{\n"a.stl": "lunate",\n"a.stl": "capitate"}', r"key 'a\.stl' is given twice"),
        (b"\xff\xfe{}", r"line 1: not UTF-8 text \(byte 0xff at column 1\)"),
    ],
)
def test_a_json_file_that_cannot_be_read_says_why(tmp_path, content, message):
    (tmp_path / "mapping.json").write_bytes(content)
    with pytest.raises(InputError, match=message):
        read_json(tmp_path / "mapping.json", "mapping file")


def test_a_byte_order_mark_is_read_past(tmp_path):
    (tmp_path / "plan.toml").write_bytes('\ufeffanatomy = "wrist"\n'.encode())
    assert read_toml(tmp_path / "plan.toml", "plan").data == {"anatomy": "wrist"}


def test_a_missing_file_or_a_folder_says_so(tmp_path):
    with pytest.raises(InputError, match=r"plan .*nothere\.toml: no such file$"):
        read_toml(tmp_path / "nothere.toml", "plan")
    with pytest.raises(InputError, match="is a folder, not a file"):
        read_toml(tmp_path, "plan")
