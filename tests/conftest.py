import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(autouse=True)
def private_cache(tmp_path_factory, monkeypatch):
    """Every test gets the same session-wide contraction cache, away from the user's."""
    folder = tmp_path_factory.getbasetemp() / "contraction-cache"
    monkeypatch.setenv("KINSKEL_CACHE_DIR", str(folder))
    return folder
