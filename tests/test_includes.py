"""Includes are confined, read once, followed without recursion, and bounded."""

import os
import sys
import time
from pathlib import Path

import pytest

from semiotics import ConfigurationError, SemioticsError, SignReferenceError, load
from semiotics.limits import Limits, use_limits


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


@pytest.mark.parametrize("target", ["/proc/self/status", "/proc/self/environ", "/etc/passwd", "../../../etc/passwd",
                                    "../outside.sign"])
def test_an_include_outside_the_including_folder_is_refused_without_quoting_it(tmp_path, target):
    write(tmp_path / "outside.sign", "SECRET_TEXT(1).\n")
    main = write(tmp_path / "inner" / "main.sign", f'include "{target}"\n')
    with pytest.raises(SignReferenceError) as info:
        load(main)
    report = info.value.render()
    assert "it lies outside" in report and "--include-path" in report
    assert info.value.position.line == 1
    assert "SECRET_TEXT" not in report and "PATH=" not in report and "root:" not in report


def test_only_sign_files_are_included(tmp_path):
    write(tmp_path / "notes.txt", "a secret line\n")
    main = write(tmp_path / "main.sign", 'include "notes.txt"\n')
    with pytest.raises(SignReferenceError, match="only .sign files can be included") as info:
        load(main)
    assert "a secret line" not in info.value.render()


def test_include_path_folders_may_be_named(tmp_path):
    write(tmp_path / "lib" / "common.sign", "shared(1).\n")
    main = write(tmp_path / "project" / "main.sign", 'include "common.sign"\ninclude "../lib/common.sign"\n')
    with pytest.raises(SignReferenceError):
        load(main)
    with use_limits(Limits(include_path=(str(tmp_path / "lib"),))):
        model = load(main)
    assert [str(f) for f in model.facts if f.predicate == "shared"] == ["shared(1)"]


def test_a_symlink_out_of_the_folder_is_refused(tmp_path):
    write(tmp_path / "secret.sign", "secret(1).\n")
    (tmp_path / "inner").mkdir()
    os.symlink(tmp_path / "secret.sign", tmp_path / "inner" / "link.sign")
    main = write(tmp_path / "inner" / "main.sign", 'include "link.sign"\n')
    with pytest.raises(SignReferenceError, match="it lies outside"):
        load(main)


def test_a_long_chain_is_followed_without_recursion(tmp_path):
    n = 1500  # beyond Python's recursion limit (1000), the depth a recursive reader failed at
    for i in range(n):
        write(tmp_path / f"f{i}.sign", f'include "f{i + 1}.sign"\nfact{i}(1).\n' if i + 1 < n else "last(1).\n")
    with pytest.raises(ConfigurationError, match="includes nested more than 64 deep") as info:
        load(tmp_path / "f0.sign")
    assert "SEMIOTICS_MAX_INCLUDE_DEPTH" in info.value.hint
    limit = sys.getrecursionlimit()
    with use_limits(Limits(max_include_depth=n + 1, max_includes=n + 1)):
        model = load(tmp_path / "f0.sign")
    assert sys.getrecursionlimit() == limit and len(model.files) == n
    assert [f.predicate for f in model.facts][:2] == ["last", f"fact{n - 2}"]


def test_a_diamond_of_includes_reads_each_file_once(tmp_path):
    depth = 30
    for level in range(depth):
        text = f'include "a{level + 1}.sign"\ninclude "b{level + 1}.sign"\n' if level + 1 < depth else ""
        write(tmp_path / f"a{level}.sign", text + f"a{level}(1).\n")
        write(tmp_path / f"b{level}.sign", text + f"b{level}(1).\n")
    start = time.perf_counter()
    model = load(tmp_path / "a0.sign")
    assert time.perf_counter() - start < 10
    assert len(model.files) == len(set(model.files)) == 2 * depth - 1
    assert len(model.facts) == 2 * depth - 1


def test_too_many_files_are_refused(tmp_path):
    main = write(tmp_path / "main.sign", "".join(f'include "f{i}.sign"\n' for i in range(20)))
    for i in range(20):
        write(tmp_path / f"f{i}.sign", f"f{i}(1).\n")
    with use_limits(Limits(max_includes=10)):
        with pytest.raises(ConfigurationError, match="more than 10 files included"):
            load(main)


def test_cycles_are_still_an_error(tmp_path):
    write(tmp_path / "a.sign", 'include "b.sign"\n')
    write(tmp_path / "b.sign", 'include "a.sign"\n')
    with pytest.raises(SignReferenceError, match="include cycle: a.sign -> b.sign -> a.sign"):
        load(tmp_path / "a.sign")


def test_a_large_file_is_refused_before_it_is_parsed(tmp_path):
    big = write(tmp_path / "big.sign", "p(1).\n" * 100_000)
    main = write(tmp_path / "main.sign", 'include "big.sign"\n')
    with use_limits(Limits(max_file_bytes=100_000)):
        for path in (big, main):
            start = time.perf_counter()
            with pytest.raises(ConfigurationError, match="larger than the limit of 100000 bytes"):
                load(path)
            assert time.perf_counter() - start < 5


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_a_device_as_the_main_file_is_refused_at_once(device):
    with pytest.raises(SignReferenceError, match="not a regular file"):
        load(Path(device))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_is_refused_without_hanging(tmp_path):
    fifo = tmp_path / "pipe.sign"
    os.mkfifo(fifo)
    with pytest.raises(SignReferenceError, match="not a regular file"):
        load(fifo)
    main = write(tmp_path / "main.sign", 'include "pipe.sign"\n')
    with pytest.raises(SignReferenceError, match="not a regular file"):
        load(main)


def test_a_folder_or_binary_file_is_a_clear_error(tmp_path):
    (tmp_path / "dir.sign").mkdir()
    with pytest.raises(SignReferenceError, match="cannot read: a folder"):
        load(tmp_path / "dir.sign")
    (tmp_path / "bin.sign").write_bytes(b"p(1).\xff\xfe")
    with pytest.raises(SemioticsError, match="not UTF-8 text"):
        load(tmp_path / "bin.sign")
