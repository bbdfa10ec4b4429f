"""Names that pick shipped files are names: paths, traversal, huge and odd strings never reach a file."""

from __future__ import annotations

import pytest

from shared.catalogue import UnknownName
from shared.environment import load_environment, load_scenario
from shared.profile import BadProfile, UnknownProfile, load_profile
from shared.text import QUOTE_LIMIT, quote

BAD = ["../../../../tmp/evil/evilmap", "/etc/passwd", "ipa-kitchen/../ipa-kitchen", "..", "a\x00b", "", " ipa-kitchen",
       "x" * 1_000_000]


@pytest.mark.parametrize("name", BAD)
@pytest.mark.parametrize("load", [load_environment, load_scenario])
def test_a_path_is_a_bad_request_and_is_quoted_short(load, name: str) -> None:
    with pytest.raises(UnknownName) as err:
        load(name)
    assert err.value.code == "bad_request"
    assert len(str(err.value)) < QUOTE_LIMIT + 400


def test_an_unshipped_name_is_not_found_and_lists_the_known() -> None:
    with pytest.raises(UnknownName) as err:
        load_environment("evilmap")
    assert err.value.code == "not_found" and "ipa-kitchen" in str(err.value)
    assert load_environment("ipa-kitchen").name


@pytest.mark.parametrize("name", BAD)
def test_profiles_are_names_too(name: str) -> None:
    with pytest.raises(BadProfile) as err:
        load_profile(name)
    assert err.value.code == "bad_request" and len(str(err.value)) < QUOTE_LIMIT + 400
    with pytest.raises(UnknownProfile):
        load_profile("evil")


def test_quote_bounds_and_says_how_long() -> None:
    assert quote("abc") == "'abc'"
    q = quote("y" * 5000)
    assert len(q) < QUOTE_LIMIT + 40 and "5000 characters" in q
