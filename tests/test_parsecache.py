"""The disk cache of parsed documents (rotoropt.files.parsecache) and load_yaml through it."""

from __future__ import annotations

import math

import pytest
import yaml

from rotoropt.errors import InputError
from rotoropt.files import parsecache
from rotoropt.formats import windio_yaml
from rotoropt.formats.windio_yaml import load_yaml

DOC = """\
name: test
numbers: [1.5, -0.0, 1e-5, .nan, .inf, 3]
nested: {a: [1, 2, {b: null}], flag: true, 7: seven}
anchor: &x [1.0, 2.0]
alias: *x
"""


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ROTOROPT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("ROTOROPT_PARSE_CACHE", raising=False)
    return tmp_path / "cache" / "parsed"


def _entries(folder):
    return sorted(folder.glob("*.marshal")) if folder.is_dir() else []


def _no_yaml(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("parsed again")

    monkeypatch.setattr(windio_yaml.yaml, "load", fail)


def _same(a, b):
    """Equal, with the same types and the same float bits (NaN, -0.0 included)."""
    if isinstance(a, dict):
        return type(b) is dict and list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return type(b) is list and len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, float):
        return type(b) is float and (math.isnan(a) and math.isnan(b)
                                     or (a == b and math.copysign(1, a) == math.copysign(1, b)))
    return type(a) is type(b) and a == b


def test_cached_document_is_the_parsed_one(cache, tmp_path, monkeypatch):
    f = tmp_path / "t.yaml"
    f.write_text(DOC)
    fresh = yaml.safe_load(DOC)
    first = load_yaml(f)
    assert _same(first, fresh)
    assert len(_entries(cache)) == 1
    _no_yaml(monkeypatch)  # the second read must come from the cache
    second = load_yaml(f)
    assert _same(second, fresh)
    second["numbers"].append(99)  # a copy: changing it changes nothing stored
    assert _same(load_yaml(f), fresh)


def test_changed_contents_are_parsed_again(cache, tmp_path):
    f = tmp_path / "t.yaml"
    f.write_text(DOC)
    assert load_yaml(f)["name"] == "test"
    f.write_text(DOC.replace("name: test", "name: other"))
    assert load_yaml(f)["name"] == "other"
    assert len(_entries(cache)) == 2


def test_key_names_the_parser_version(cache):
    calls = []

    def parse(raw):
        calls.append(raw)
        return {"n": len(raw)}

    assert parsecache.cached_parse(b"abc", parse, "p 1") == {"n": 3}
    assert parsecache.cached_parse(b"abc", parse, "p 1") == {"n": 3}
    assert len(calls) == 1
    assert parsecache.cached_parse(b"abc", parse, "p 2") == {"n": 3}
    assert len(calls) == 2


@pytest.mark.parametrize("damage", ["truncate", "flip", "foreign", "empty"])
def test_damaged_entry_is_detected_and_replaced(cache, tmp_path, damage):
    f = tmp_path / "t.yaml"
    f.write_text(DOC)
    load_yaml(f)
    (entry,) = _entries(cache)
    blob = entry.read_bytes()
    entry.write_bytes({"truncate": blob[:-7],
                       "flip": blob[:-3] + bytes([blob[-3] ^ 0xFF]) + blob[-2:],
                       "foreign": b"something else entirely",
                       "empty": b""}[damage])
    assert _same(load_yaml(f), yaml.safe_load(DOC))
    assert entry.read_bytes() == blob  # rewritten whole


def test_entry_of_other_bytes_under_the_same_name_is_not_used(cache):
    parsecache.cached_parse(b"one", lambda raw: "ONE", "p")
    (entry,) = _entries(cache)
    # the name holds 32 hex digits of the key; the entry holds the whole key
    other = parsecache._key(b"two", "p")
    entry.rename(cache / f"{other[:32]}.marshal")
    assert parsecache.cached_parse(b"two", lambda raw: "TWO", "p") == "TWO"


def test_unstorable_document_is_parsed_every_time(cache, tmp_path):
    f = tmp_path / "d.yaml"
    f.write_text("when: 2024-05-01\n")
    d = load_yaml(f)
    assert str(d["when"]) == "2024-05-01"
    assert _entries(cache) == []
    assert load_yaml(f) == d


def test_switched_off(cache, tmp_path, monkeypatch):
    monkeypatch.setenv("ROTOROPT_PARSE_CACHE", "0")
    f = tmp_path / "t.yaml"
    f.write_text(DOC)
    load_yaml(f)
    assert _entries(cache) == []


def test_unwritable_cache_still_parses(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("ROTOROPT_CACHE_DIR", str(blocker))
    f = tmp_path / "t.yaml"
    f.write_text(DOC)
    assert _same(load_yaml(f), yaml.safe_load(DOC))


def test_errors_are_unchanged_and_not_cached(cache, tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("a: [1, 2\n")
    for _ in range(2):
        with pytest.raises(InputError, match="not valid YAML"):
            load_yaml(f)
    g = tmp_path / "bin.yaml"
    g.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InputError, match="UTF-8"):
        load_yaml(g)
    h = tmp_path / "list.yaml"
    h.write_text("- 1\n- 2\n")
    for _ in range(2):  # cached, and still refused as a top level
        with pytest.raises(InputError, match="must be a mapping"):
            load_yaml(h)
    assert len(_entries(cache)) == 1


def _same_obj(a, b, path="rotor"):
    """Recursively equal, arrays bit for bit (dataclasses, dicts, lists, numpy, floats)."""
    import dataclasses

    import numpy as np

    assert type(a) is type(b), path
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            _same_obj(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, dict):
        assert list(a) == list(b), path
        for k in a:
            _same_obj(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same_obj(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, path
        assert a.tobytes() == b.tobytes(), path
    elif isinstance(a, float):
        assert _same(a, b), path
    elif hasattr(a, "__dict__") and not isinstance(a, type):
        _same_obj(vars(a), vars(b), path)
    else:
        assert a == b, path


def test_windio_turbine_is_the_same_from_the_cache(cache, monkeypatch):
    """The bundled IEA-15 windIO turbine (what the thrust-cap study reads): the Rotor
    built from the cached document is the Rotor built from a fresh parse, bit for bit."""
    from rotoropt.formats.turbine import load_turbine, resolve_turbine

    try:
        path = resolve_turbine("IEA-15-240-RWT")
    except InputError:
        pytest.skip("the windIO package's examples are not installed")
    if path.suffix.lower() not in (".yaml", ".yml"):
        pytest.skip("the bundled IEA-15 turbine is not read from windIO here")
    monkeypatch.setenv("ROTOROPT_PARSE_CACHE", "0")
    fresh = load_turbine("IEA-15-240-RWT", n_stations=30)
    monkeypatch.delenv("ROTOROPT_PARSE_CACHE")
    first = load_turbine("IEA-15-240-RWT", n_stations=30)  # parses and stores
    assert len(_entries(cache)) == 1
    _no_yaml(monkeypatch)
    cached = load_turbine("IEA-15-240-RWT", n_stations=30)
    _same_obj(fresh, first)
    _same_obj(fresh, cached)


def test_least_recently_used_entries_are_removed(cache, monkeypatch):
    monkeypatch.setattr(parsecache, "MAX_ENTRIES", 3)
    import os
    import time

    for i in range(3):
        parsecache.cached_parse(f"doc {i}".encode(), lambda raw: raw.decode(), "p")
    keys = [parsecache._key(f"doc {i}".encode(), "p")[:32] + ".marshal" for i in range(4)]
    old = time.time() - 100
    for i in range(3):  # doc 0 the oldest, then 1, then 2
        os.utime(cache / keys[i], (old + i, old + i))
    # doc 0 is read (and so used last): doc 1 is the one a fourth entry removes
    assert parsecache.cached_parse(b"doc 0", lambda raw: "parsed again", "p") == "doc 0"
    parsecache.cached_parse(b"doc 3", lambda raw: raw.decode(), "p")
    assert sorted(e.name for e in _entries(cache)) == sorted([keys[0], keys[2], keys[3]])
