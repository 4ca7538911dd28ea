"""Tests of guide_diagram.sim.yaml_check: one-line YAML errors with line and column."""

from __future__ import annotations

import os

import pytest

from guide_diagram.sim.yaml_check import check_yaml, read_yaml_file


@pytest.mark.parametrize("text, where, words", [
    ("a: 1\na: 2\n", "f.yaml:2:1:", "duplicate key 'a' (first given on line 1)"),
    ("a: {b: 1, b: 2}\n", "f.yaml:1:11:", "duplicate key 'b'"),
    ("a:\n\tb: 1\n", "f.yaml:2:1:", "tab"),
    ("a: *nowhere\n", "f.yaml:1:4:", "undefined alias"),
    ("a: 1\x00\n", "f.yaml:1:5:", "#x0000"),
    ("a: [1, 2\n", "f.yaml:2:1:", "expected ',' or ']'"),
    ("- 1\n- 2\n", "f.yaml:1:1:", "must be a mapping"),
    ("just text", "f.yaml:1:1:", "must be a mapping"),
])
def test_errors_are_one_line_with_line_and_column(text, where, words):
    with pytest.raises(ValueError) as e:
        check_yaml(text, "f.yaml")
    message = str(e.value)
    assert message.startswith(where) and words in message
    assert "\n" not in message


def test_drake_tags_and_plain_data_pass():
    text = "path:\n  segments:\n  - !Line {start: [0, 0], end: [1, 0]}\nseed: 3\n"
    assert check_yaml(text, "x") == {"path": {"segments": [{"start": [0, 0], "end": [1, 0]}]},
                                     "seed": 3}
    assert check_yaml("", "x") is None
    assert check_yaml("a: 1\nb: {a: 1}\n", "x") == {"a": 1, "b": {"a": 1}}  # same key, 2 maps


def test_read_yaml_file_refuses_missing_folders_binary_and_unreadable(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        read_yaml_file(tmp_path / "nope.yaml")
    with pytest.raises(ValueError, match="is a directory"):
        read_yaml_file(tmp_path)
    binary = tmp_path / "b.yaml"
    binary.write_bytes(b"a: 1\n\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match=r"b\.yaml:2:1: not UTF-8 text"):
        read_yaml_file(binary)
    if os.geteuid() != 0:  # root reads anything
        locked = tmp_path / "locked.yaml"
        locked.write_text("a: 1\n")
        locked.chmod(0)
        with pytest.raises(ValueError, match="cannot be read"):
            read_yaml_file(locked)
    good = tmp_path / "g.yaml"
    good.write_text("a: 1\n")
    assert read_yaml_file(good) == "a: 1\n"
