"""Fixtures shared by the whole suite, and the hypothesis profiles.

``HYPOTHESIS_PROFILE=quick`` (``make quick``) runs every property on a few examples, however
many the test asks for; the default profile runs each on as many as it asks for.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

from cokitting.scheduling import BACKENDS
from postgres_server import postgres_url

__all__ = ["postgres_url"]  # a fixture of the whole suite

#: Fixtures that start a server or a browser of their own: a test that takes one is slow.
SLOW_FIXTURES = frozenset({"postgres_url", "browser_context"})
#: The environment variable that chooses the hypothesis profile.
PROFILE_VARIABLE = "HYPOTHESIS_PROFILE"
QUICK_EXAMPLES = 5

settings.register_profile("quick", max_examples=QUICK_EXAMPLES, deadline=None)
settings.load_profile(os.environ.get(PROFILE_VARIABLE, "default"))


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark slow the tests that start a server or a browser; under the quick profile, cap a
    property's own example count at the profile's."""
    for item in items:
        if SLOW_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)
    if os.environ.get(PROFILE_VARIABLE) != "quick":
        return
    for item in items:
        test = getattr(item, "obj", None)
        own = getattr(test, "_hypothesis_internal_use_settings", None)  # set by @settings
        if own is not None and own.max_examples > QUICK_EXAMPLES:
            test._hypothesis_internal_use_settings = settings(own, max_examples=QUICK_EXAMPLES)


@pytest.fixture(
    params=[
        pytest.param(name, marks=pytest.mark.slow) if name == "milp" else name
        for name in sorted(BACKENDS)
    ]
)
def solver(request: pytest.FixtureRequest) -> str:
    """Every solver backend: a test that takes this fixture runs once per backend (the MILP's
    runs are slow: its big-M relaxation is weak)."""
    return str(request.param)
