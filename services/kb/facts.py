"""The planner's initial state in the fetch domain's vocabulary, built from what the KB believes."""

from __future__ import annotations

from shared.messages.kb import Atom, FactsReply, ObjectInfo


def item_atoms(info: ObjectInfo, candidates: list[str]) -> list[list[str]]:
    """Atoms about one item: where it may be (or was seen), or that it is held, on the tray, delivered."""
    match info.status:
        case "on_workspace" if info.detected:
            return [["candidate", info.name, info.parent], ["located", info.name, info.parent]]
        case "on_workspace" | "unknown":
            return [["candidate", info.name, ws] for ws in candidates]
        case "grasped":
            return [["holding", info.name]]
        case "on_tray":
            return [["on-tray", info.name]]
        case "delivered":
            return [["delivered", info.name]]


def facts(items: list[ObjectInfo], candidates: dict[str, list[str]], workspaces: list[str],
          places: list[str], robot_at: str) -> FactsReply:
    """FactsReply for `items`; `candidates` maps each item to its workspace_of order (most likely first)."""
    atoms = [["robot-at", robot_at]]
    for info in items:
        atoms += item_atoms(info, candidates.get(info.name, []))
    if not any(info.status == "grasped" for info in items):
        atoms.append(["gripper-empty"])
    atoms.append(["user-at", "order"])
    return FactsReply(objects={"item": [i.name for i in items], "workspace": workspaces, "place": places},
                      atoms=[Atom(a) for a in atoms])
