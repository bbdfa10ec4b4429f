"""The planner's initial state in the fetch domain's vocabulary, built from what the KB believes."""

from __future__ import annotations

from shared.geometry import Point2
from shared.messages.kb import Atom, FactsReply, ObjectInfo


def item_atoms(info: ObjectInfo, candidates: list[str]) -> list[list[str]]:
    """Atoms about one item: where it may be (or was seen), or that it is held, on the tray, delivered;
    `believed` marks the KB's estimate while no search for the item has failed (after a miss the
    estimate is only the next most likely, and the planner may prefer a nearer candidate)."""
    match info.status:
        case "on_workspace" if info.detected:
            return [["candidate", info.name, info.parent], ["located", info.name, info.parent]]
        case "on_workspace" | "unknown":
            believed = [["believed", info.name, info.parent]] if info.parent in candidates and not info.not_found_on else []
            return [["candidate", info.name, ws] for ws in candidates] + believed
        case "grasped":
            return [["holding", info.name]]
        case "on_tray":
            return [["on-tray", info.name]]
        case "delivered":
            return [["delivered", info.name]]


def facts(items: list[ObjectInfo], candidates: dict[str, list[str]], workspaces: list[str],
          places: list[str], robot_at: str, positions: dict[str, Point2] | None = None) -> FactsReply:
    """FactsReply for `items`; `candidates` maps each item to its workspace_of order (most likely first);
    `positions` of the workspaces and places let the planner weigh travel."""
    atoms = [["robot-at", robot_at]]
    for info in items:
        atoms += item_atoms(info, candidates.get(info.name, []))
    if not any(info.status == "grasped" for info in items):
        atoms.append(["gripper-empty"])
    atoms.append(["user-at", "order"])
    return FactsReply(objects={"item": [i.name for i in items], "workspace": workspaces, "place": places},
                      atoms=[Atom(a) for a in atoms], positions=positions or {})
