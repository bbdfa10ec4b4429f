"""The names the fetch machines share: the outcomes their states end with, and the userdata keys of the
task's counters, so a transition and the state it follows cannot disagree on a misspelt string."""

from __future__ import annotations

SUCCEEDED = "succeeded"
FAILED = "failed"
FOUND = "found"
"""Detect, and a search's scan: the object was seen."""
NOT_SEEN = "not_seen"
"""Detect: not seen from this pose."""
EXHAUSTED = "exhausted"
"""A search's scan: every scan pose tried, the object not seen."""
NOT_FOUND = "not_found"
"""A search, and the plan it belongs to: the object is not on the workspace (the KB has been told)."""
REACHABLE = "reachable"
UNREACHABLE = "unreachable"
"""The reach re-check: whether the current pose grasps the detected object."""
BLOCKED = "blocked"
"""A drive into the grasp region: people kept the base out of it past the simulator's patience."""
IN_THE_WAY = "in_the_way"
"""A drive to a scan pose: another robot of the fleet kept the base from it past the simulator's patience."""
AGAIN = "again"
GIVE_UP = "give_up"
"""A retry decision: try once more, or stop because the limit is reached."""
TRY_HERE = "try_here"
"""The reach re-check's retry decision at its limit: grasp from where the base stands."""

REPLANS = "replans"
REGROUNDINGS = "regroundings"
GRASP_ATTEMPTS = "grasp_attempts"
COUNTERS = (REPLANS, REGROUNDINGS, GRASP_ATTEMPTS)
"""Userdata keys: how often the task planned again, grounded again and tried a grasp. The task starts them at
0 in the root userdata; every container on the way to a state that counts declares them as input and output
keys, so each count is visible where it is kept and comes back up for the task's result."""

PARKING = "parking"
"""Userdata key: where the task's reset started the robot, a fleet robot's parking place (generic_states.Park)."""
SIGHTINGS = "sightings"
"""Userdata key: the detections of the object since it last may have moved (their mean is the detection)."""
FAILED_GRASPS = "failed_grasps"
"""Userdata key: the grasps that failed for the task's object (a grasp of a type from a bearing, or a drive to
where it works): the grounding closes each type round its bearing."""
