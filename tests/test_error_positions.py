"""Every error the project reports carries FILE:LINE:COL where the input has a place."""

from pathlib import Path

import pytest

from semiotics import load
from semiotics.cli import main
from semiotics.errors import ConfigurationError, SignSyntaxError
from semiotics.files import decode_source


def test_a_non_utf8_file_is_reported_at_its_line_and_column(tmp_path, capsys):
    path = tmp_path / "bad.sign"
    path.write_bytes('sign a { name "é" }\nsign \xff { }\n'.encode().replace(b"\xc3\xbf", b"\xff"))
    assert main(["check", str(path)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[0] == f"{path}:2:6: error: the file is not UTF-8 text: byte 0xff cannot start a character"
    assert err[1:3] == ["    sign \ufffd { }", "         ^"]


def test_a_non_utf8_include_is_reported_in_the_included_file(tmp_path):
    (tmp_path / "inc.sign").write_bytes(b"# caf\xe9\n")
    (tmp_path / "main.sign").write_text('include "inc.sign"\n')
    with pytest.raises(SignSyntaxError) as info:
        load(tmp_path / "main.sign")
    pos = info.value.position
    assert Path(pos.file).name == "inc.sign" and (pos.line, pos.column) == (1, 6)


def test_the_column_counts_characters_not_bytes():
    with pytest.raises(SignSyntaxError) as info:
        decode_source("é€".encode() + b"\x80", "f.sign")
    assert (info.value.position.line, info.value.position.column) == (1, 3)


@pytest.mark.parametrize("value", ["x.txt", "models/paper", "C:\\models\\paper.txt"])
def test_a_path_not_ending_in_sign_is_refused_not_parsed(value):
    with pytest.raises(ConfigurationError, match="looks like a path"):
        load(value)


def test_a_path_object_with_another_suffix_is_read(tmp_path):
    path = tmp_path / "model.txt"
    path.write_text("is_a(a, b).\n")
    assert [str(f) for f in load(path).facts if f.predicate == "is_a"] == ["is_a(a, b)"]


def test_text_is_still_text():
    assert [s.name for s in load('sign food { name "F" }').signs][-1] == "food"
    assert load("") is not None


def test_a_byte_order_mark_is_not_text(tmp_path):
    path = tmp_path / "bom.sign"
    path.write_bytes(b"\xef\xbb\xbfis_a(a, b).\n")
    assert [str(f) for f in load(path).facts if f.predicate == "is_a"] == ["is_a(a, b)"]


@pytest.mark.parametrize(("text", "where", "message"), [
    ("arm,run,episode,food\n", 1, "no curves"),
    ("arm,run,episode,food\nx,0,1,nan\n", 2, "bad row"),
    ("arm,run,episode,food\nx,0,1,5\nx,0,2,-1\n", 3, "bad row"),
])
def test_bad_curves_files_are_positioned(tmp_path, capsys, text, where, message):
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "curves.csv").write_text(text)
    assert main(["plot", str(tmp_path / "e"), "-o", str(tmp_path / "p.png")]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"{tmp_path / 'e' / 'curves.csv'}:{where}:1: error: {message}")
    assert not (tmp_path / "p.png").exists()


def test_a_bad_override_is_reported_once(capsys):
    from tests.conftest import PAPER

    assert main(["run", str(PAPER), "--set", "experiment.fig4.episode=0"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("--set experiment.fig4.episode=0: error: 'episode' must be positive, not 0\n")
    assert err.count("error:") == 1
