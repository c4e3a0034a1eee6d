"""Shared test fixtures: the public reference data beside the checkout, read at run time."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"


def shared_path(*parts: str) -> Path:
    """A file of the shared reference data; skip the test with a reason if it is absent."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"reference data not available: ../shared/data/{'/'.join(parts)}")
    return path


@pytest.fixture(scope="session", autouse=True)
def _compiled_cache(tmp_path_factory):
    """One cache of compiled functions for the whole session: each structure compiles once.

    A run starts from an empty cache, so the suite exercises compiling as a fresh
    machine does, and never touches the user's cache.
    """
    import os

    if "ROTOROPT_CACHE_DIR" not in os.environ:
        os.environ["ROTOROPT_CACHE_DIR"] = str(tmp_path_factory.mktemp("compiled"))
    # the NLP functions compile per problem structure (~30 s each, and the suite poses
    # hundreds): only tests/test_nlp_compiled.py compiles them, on purpose
    os.environ.setdefault("ROTOROPT_COMPILE_NLP", "0")
    yield
