"""The host roles of a deployment, kept free of heavy imports so that the CLI can offer them as choices."""

from typing import Literal

Role = Literal["all", "robot", "server"]
ROLES: tuple[Role, ...] = ("all", "robot", "server")
