"""Doctests of README.md and docs/*.md run in a temporary folder (their examples save files)."""

import pytest


@pytest.fixture(autouse=True)
def _doctests_in_a_temporary_folder(request, tmp_path, monkeypatch):
    if isinstance(request.node, pytest.DoctestItem):
        monkeypatch.chdir(tmp_path)
