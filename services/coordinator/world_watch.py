"""The simulator under a task, known by its boot id (in every sim state): notices that it restarted mid-task (as
soon as its liveliness token goes, even inside a call the old simulator will never answer), and
judges whether the task can go on in the world the simulator has now (it then plans again from the KB, so it
re-localises, re-grounds and re-detects before acting) or whether what the task had done there is gone."""

from __future__ import annotations

from shared.messages import sim
from shared.messages.coordinator import StepRecord
from shared.rpc import Client, RemoteError, RpcError

STATE_TIMEOUT_S = 5.0


class SimWatch:
    """The boot id of the simulator a task drives, checked when its token went away or a call was retried."""

    def __init__(self, client: Client, boot: str = "") -> None:
        self.client = client
        self.boot = boot
        self._seen: tuple[int, int] | None = None if boot else self._marks()  # a boot from an old run: check it first

    def _marks(self) -> tuple[int, int]:
        """What changes when the simulator may have restarted: its token's departures, the client's retries."""
        return self.client.departures("sim"), self.client.retries

    def state(self) -> sim.SimState:
        """The simulator's state now (RpcError if it has none: no scenario loaded)."""
        return self.client.call("sim", "state", sim.StateRequest(), sim.SimState, STATE_TIMEOUT_S)

    def learn(self) -> None:
        """Note the simulator's boot once the task has a world in it (after its first sim call)."""
        if not self.boot:
            try:
                self.boot = self.state().boot
            except RpcError:
                return
            self._seen = self._marks()

    def restarted(self, gone: bool = False) -> str:
        """Why the simulator is not the one the task knew ("" if it is); asks it only when it may have restarted,
        or when `gone` (its token went, or a call found nobody, mid-call): then one that does not come back while
        the client waits for it is a reason too."""
        if not self.boot or (self._marks() == self._seen and not gone):
            return ""
        self._seen = self._marks()
        try:
            boot = self.state().boot
        except RemoteError as exc:  # it answers, but has no world: a restart that lost it
            return f"the simulator restarted ({exc.message})"
        except RpcError as exc:
            if gone:
                return f"the simulator went away mid-call and did not come back ({exc.message})"
            self._seen = None  # not back yet: look again at the next call
            return ""
        return "" if boot == self.boot else f"the simulator restarted (boot {self.boot} -> {boot})"

    def world_lost(self, obj: str, steps: list[StepRecord]) -> str:
        """After a restart: "" when the task can go on in the simulator's world now (whose boot it then takes on),
        else what of the task's work is gone."""
        try:
            state = self.state()
        except RpcError as exc:
            return f"its world is gone ({exc.message})"
        self.boot, self._seen = state.boot, self._marks()
        done = {s.call for s in steps if s.ok}
        if "sim.put_on_tray" in done and "sim.deliver" not in done and obj not in state.tray:
            return f"{obj} is no longer on the tray"
        if "sim.grasp" in done and "sim.put_on_tray" not in done and state.holding != obj:
            return f"{obj} is no longer in hand"
        return ""
