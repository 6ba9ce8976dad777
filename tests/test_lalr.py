"""The LALR tables cached once per machine (cpsdsl/lalr.py): the same parser from the cache as
built afresh, a damaged cache file rebuilt, and no cache where the folder is not private."""

import os
import stat

import lark
import pytest

from cpsdsl.lalr import cache_folder, lalr
from conftest import ROOT

pytestmark = pytest.mark.unit

GRAMMAR = (ROOT / "cpsdsl" / "grammar" / "cps.lark").read_text()
OPTIONS = dict(lexer="contextual", propagate_positions=True, maybe_placeholders=True)
TEXT = (ROOT / "scenarios" / "burner.cps").read_text()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return tmp_path / "xdg" / "cpsdsl"


def test_the_cached_tables_parse_as_the_built_ones(cache):
    fresh = lark.Lark(GRAMMAR, parser="lalr", **OPTIONS).parse(TEXT)
    first = lalr(GRAMMAR, **OPTIONS)
    (written,) = cache.iterdir()
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    mtime = written.stat().st_mtime_ns
    second = lalr(GRAMMAR, **OPTIONS)  # read from the file, which stays as it was
    assert written.stat().st_mtime_ns == mtime
    assert first.parse(TEXT) == second.parse(TEXT) == fresh


def test_other_options_or_another_grammar_get_a_file_of_their_own(cache):
    lalr(GRAMMAR, **OPTIONS)
    lalr(GRAMMAR, **{**OPTIONS, "propagate_positions": False})
    lalr(GRAMMAR + "\n// another grammar\n", **OPTIONS)
    assert len(list(cache.iterdir())) == 3


def test_a_damaged_cache_file_is_ignored_and_written_again(cache):
    lalr(GRAMMAR, **OPTIONS)
    (written,) = cache.iterdir()
    good = written.read_bytes()
    written.write_bytes(good[: len(good) // 2])  # a file cut short (not by cpsdsl, whose writes are whole)
    assert lalr(GRAMMAR, **OPTIONS).parse(TEXT) == lark.Lark(GRAMMAR, parser="lalr", **OPTIONS).parse(TEXT)
    (again,) = cache.iterdir()
    assert len(again.read_bytes()) > len(good) // 2
    mtime = again.stat().st_mtime_ns
    lalr(GRAMMAR, **OPTIONS)
    assert again.stat().st_mtime_ns == mtime  # whole again: read, not written


def test_a_folder_others_can_write_is_never_read(cache):
    cache.mkdir(parents=True)
    os.chmod(cache, 0o777)  # a pickle planted there would run code: no cache at all
    assert cache_folder() is None
    lalr(GRAMMAR, **OPTIONS)
    assert list(cache.iterdir()) == []


def test_without_a_folder_the_tables_are_built_as_before(tmp_path, monkeypatch):
    blocked = tmp_path / "file"
    blocked.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocked))  # a file where the folder would go
    assert cache_folder() is None
    assert lalr(GRAMMAR, **OPTIONS).parse(TEXT) == lark.Lark(GRAMMAR, parser="lalr", **OPTIONS).parse(TEXT)
