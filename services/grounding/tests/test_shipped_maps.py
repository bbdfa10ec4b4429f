"""Every object of every shipped map grounds, or is refused with a grounding error: never a crash."""

from __future__ import annotations

import pytest

from services.grounding.answers import answer_grasp
from services.grounding.scene import environment_scene
from shared.environment import environment_names, load_environment
from shared.errors import DomainError
from shared.geometry import Pose2D
from shared.profile import UnreachableAltitude

CASES = [(env, o.name) for env in environment_names() for o in load_environment(env).objects]


@pytest.mark.parametrize("env, obj", CASES)
def test_shipped_object_grounds_or_is_refused_cleanly(env, obj):
    req = environment_scene(env, obj, Pose2D(0.0, 0.0, 0.0))
    try:
        reply = answer_grasp(req)
    except UnreachableAltitude:
        z = load_environment(env).location(obj).z
        assert z < 0.75 or z >= 1.10
        return
    except DomainError as exc:
        pytest.fail(f"{env}/{obj} at altitude {load_environment(env).location(obj).z:.2f}: {exc}")
    assert 0.0 < reply.c <= 1.0 and reply.band[0] < reply.band[1]
