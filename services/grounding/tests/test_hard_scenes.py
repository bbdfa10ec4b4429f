"""The grounding answers the hard world's stored scenes (services/grounding/hard_scenes.py) as it did when they were
recorded: same errors, grasp types, p*, c, c* and region, to TOL. Guards the speed work on the grounding against any
change of its answers."""

from __future__ import annotations

import math

import msgspec

from services.grounding.hard_scenes import Answer, answer, load_hard_scenes

TOL = 1e-9


def differences(got: Answer, want: Answer) -> list[str]:
    """The fields where two answers differ: exactly for text and counts, beyond TOL (relative to 1) for numbers."""
    out = []
    for field in want.__struct_fields__:
        a, b = getattr(got, field), getattr(want, field)
        if isinstance(b, float | tuple):
            pairs = zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,))
            if not all(math.isclose(x, y, rel_tol=TOL, abs_tol=TOL) for x, y in pairs):
                out.append(f"{field}: {a} != {b}")
        elif a != b:
            out.append(f"{field}: {a!r} != {b!r}")
    return out


def test_the_scenes_hold_clutter_people_and_failures() -> None:
    scenes = load_hard_scenes()
    assert len(scenes) >= 100
    assert any(s.clutter and s.people for s in scenes)
    assert any(s.exclude for s in scenes) and any(s.failed for s in scenes) and any(not s.sweep for s in scenes)
    assert any(s.answer.error for s in scenes) and any(not s.answer.error for s in scenes)


def test_every_stored_scene_is_answered_as_recorded() -> None:
    wrong = {f"scene {k} (trial {s.trial}, {s.env})": d for k, s in enumerate(load_hard_scenes()) if (d := differences(answer(s), s.answer))}
    assert wrong == {}


def test_a_changed_answer_is_told() -> None:
    scene = next(s for s in load_hard_scenes() if not s.answer.error and s.answer.open_types != ["top"])
    moved = msgspec.structs.replace(scene.answer, pose=(scene.answer.pose[0] + 1e-6, *scene.answer.pose[1:]), open_types=["top"])
    assert [d.split(":")[0] for d in differences(answer(scene), moved)] == ["open_types", "pose"]
