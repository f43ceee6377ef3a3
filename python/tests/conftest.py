"""Fixtures of the Python tests: the repository's demo scene, a prediction
cache of the session's own (shared with the CLI runs, as a user's is), and
the `drape` binary that tools/test built (DRAPE_BIN)."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "tests" / "data" / "scene_pullover_node10"


@pytest.fixture(scope="session", autouse=True)
def cache(tmp_path_factory):
    """Every prediction set of the session, Python's and the CLI's, in one
    scratch cache."""
    path = tmp_path_factory.mktemp("cache")
    os.environ["DRAPE_CACHE"] = str(path)
    return path


@pytest.fixture(scope="session")
def scene():
    return SCENE


@pytest.fixture(scope="session")
def drape_bin():
    """The CLI, to compare with; tools/test sets DRAPE_BIN to the binary
    `cargo test --workspace` built."""
    path = os.environ.get("DRAPE_BIN")
    if not path or not Path(path).is_file():
        pytest.skip("DRAPE_BIN is not the drape binary (tools/test sets it); no CLI to compare with")
    return path


@pytest.fixture(scope="session")
def run_cli(drape_bin, cache):
    def run(*args):
        out = subprocess.run(
            [drape_bin, *map(str, args)],
            capture_output=True,
            text=True,
            env={**os.environ, "DRAPE_CACHE": str(cache)},
        )
        assert out.returncode == 0, out.stdout + out.stderr
        return out.stdout

    return run


@pytest.fixture(scope="session")
def garment(scene):
    import drape

    return drape.Garment.load(scene / "garment.json")


@pytest.fixture(scope="session")
def prediction(garment):
    import drape

    return drape.predict(garment)


@pytest.fixture(scope="session")
def look(scene):
    import drape

    return drape.read_scene(scene)
