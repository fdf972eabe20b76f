"""Fixtures of the missions tests (the helpers themselves live in ``missions_fixtures``)."""

from __future__ import annotations

import pytest
from missions_fixtures import GCS_IDS, MemoryLink

from missions.transfer import MissionClientTransfer, MissionTransferServer


@pytest.fixture
def make_link():
    def factory(server: MissionTransferServer | None = None, **kwargs) -> MemoryLink:
        client = MissionClientTransfer(target_system=1, target_component=1,
                                       own_system=GCS_IDS[0], own_component=GCS_IDS[1])
        return MemoryLink(client, server or MissionTransferServer(system_id=1, component_id=1), **kwargs)

    return factory
