"""The one YAML reader: plain data only, every refusal one error naming the file and the line."""

from __future__ import annotations

from pathlib import Path

import pytest

from pepper_sim.files.yaml_reader import MAX_DEPTH, MAX_YAML_BYTES, YamlFileError, read_yaml


def _read(tmp_path: Path, text: str) -> object:
    path = tmp_path / "doc.yaml"
    path.write_text(text)
    return read_yaml(path)


def test_plain_documents_are_read_with_1e_minus_3_as_a_float(tmp_path) -> None:
    assert _read(tmp_path, "train: {lr: 1e-3, batch_size: 2}\nclasses: [wave, fly]\nname: 'x'\n") == {
        "train": {"lr": 0.001, "batch_size": 2}, "classes": ["wave", "fly"], "name": "x"}
    assert _read(tmp_path, "") is None


@pytest.mark.parametrize(("text", "line", "says"), [
    ("a: &x [1, 2]\nb: *x\n", 1, "anchor &x refused"),
    ("a: [1]\nb: *x\n", 2, "alias *x refused"),
    ("a: 1\n1: b\n", 2, "mapping key '1' must be a string"),
    ("a: {null: 1}\n", 1, "mapping key 'null' must be a string"),
    ("a: 1\na: 2\n", 2, "mapping key 'a' repeated"),
    ("a: !!python/object/apply:os.system [ls]\n", 1, "tag 'tag:yaml.org,2002:python/object/apply:os.system' refused"),
    ("a: !custom 1\n", 1, "tag '!custom' refused"),
    ("a:\n  <<: {b: 1}\n", 2, "mapping key '<<' must be a string"),
    ("x: " + "[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1) + "\n", 1, f"nested more than {MAX_DEPTH} levels"),
    ("- " * (MAX_DEPTH + 1) + "x\n", 1, f"nested more than {MAX_DEPTH} levels"),
    ("a: [1\n", 2, "not valid YAML"),
    ("a: 1\n---\nb: 2\n", 2, "not valid YAML"),
])
def test_refusals_name_the_file_and_the_line(tmp_path, text, line, says) -> None:
    with pytest.raises(YamlFileError) as info:
        _read(tmp_path, text)
    message = str(info.value)
    assert message.startswith(f"{tmp_path / 'doc.yaml'}: line {line}: ") and says in message, message
    assert "\n" not in message


def test_nesting_inside_quotes_and_comments_is_not_counted(tmp_path) -> None:
    deep = "[" * (MAX_DEPTH + 5)
    assert _read(tmp_path, f"a: '{deep}'  # {deep}\nb: \"{deep}\"\n") == {"a": deep, "b": deep}


def test_size_and_content_bounds(tmp_path) -> None:
    path = tmp_path / "big.yaml"
    path.write_text("a: " + "x" * MAX_YAML_BYTES + "\n")
    with pytest.raises(ValueError, match=f"more than the {MAX_YAML_BYTES}"):
        read_yaml(path)
    with pytest.raises(YamlFileError, match=r"doc\.yaml: not valid YAML \(ValueError: Exceeds the limit"):
        _read(tmp_path, "a: " + "1" * 5000 + "\n")
    with pytest.raises(YamlFileError, match=r"doc\.yaml: not valid YAML .*unacceptable character"):
        _read(tmp_path, "a: \x00\n")
