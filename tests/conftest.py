"""Shared fixtures (the helpers they use are in helpers.py) and the order of collection."""

from __future__ import annotations

import pytest

from helpers import Sim, settings, swept


@pytest.fixture
def sim_factory():
    return lambda **changes: Sim(settings(**changes))


@pytest.fixture(scope="session")
def sweep_db(tmp_path_factory):
    """``sweep_db(text)``: the results database of the sweep file ``text`` (see
    :func:`helpers.swept`), made once per text in a session; copy it before changing it."""
    made = {}

    def build(text: str):
        if text not in made:
            made[text] = swept(text, tmp_path_factory.mktemp("swept"))
        return made[text]

    return build


#: Modules whose tests take longest (a fresh venv built from a wheel; a property test of
#: 200 commands): they are collected first, so that under pytest-xdist (``-n``, set in
#: pyproject.toml) they start at once and the workers finish together.
FIRST = ("test_install.py", "test_hostile_db.py")


def pytest_collection_modifyitems(session, config, items):
    def rank(item):
        name = item.path.name
        if name in FIRST:
            return FIRST.index(name)
        return len(FIRST) + (0 if item.get_closest_marker("slow") else 1)

    items.sort(key=rank)  # stable: the order within a rank is the files' own
