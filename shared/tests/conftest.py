from pathlib import Path

import pytest

from shared.testing import running_router

ECHO_REGISTRY = Path(__file__).with_name("echo_services.toml")


@pytest.fixture
def router():
    with running_router() as endpoint:
        yield endpoint
