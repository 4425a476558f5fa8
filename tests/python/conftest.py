"""What the Python tests share: the paths ctest gives them (python/CMakeLists.txt) and the CLI, run as a lab runs it.

RATBODY_TEST_MODEL  the small model the fixture test python.fixture_model trains (simulate 120 frames, 3 epochs)
RATBODY_TEST_DATA   the simulated dataset it was trained on
RATBODY_TEST_MODEL_NO_EYES  a model trained on the imported DANNCE fixture: 8 keypoints (DANNCE has no eyes)
RATBODY_CLI         the built `ratbody` tool
RATBODY_SOURCE_DIR  the checkout (assets/maps)
RATBODY_SHARED_DIR  ../shared beside it (fixtures/)
"""
import os
import pathlib
import subprocess

import pytest


def _env_path(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set: run the Python tests through ctest (python.pytest)")
    path = pathlib.Path(value)
    if not path.exists():
        pytest.fail(f"{name}={value} does not exist")
    return path


@pytest.fixture(scope="session")
def model_path():
    return _env_path("RATBODY_TEST_MODEL")


@pytest.fixture(scope="session")
def no_eyes_model_path():
    return _env_path("RATBODY_TEST_MODEL_NO_EYES")


@pytest.fixture(scope="session")
def dataset_dir():
    return _env_path("RATBODY_TEST_DATA")


@pytest.fixture(scope="session")
def source_dir():
    return _env_path("RATBODY_SOURCE_DIR")


@pytest.fixture(scope="session")
def fixtures_dir():
    return _env_path("RATBODY_SHARED_DIR") / "fixtures"


@pytest.fixture(scope="session")
def dannce_file(fixtures_dir):
    return fixtures_dir / "dannce" / "save_data_AVG.mat"


@pytest.fixture(scope="session")
def dannce_map(source_dir):
    return source_dir / "assets" / "maps" / "dannce_mouse22.json"


@pytest.fixture(scope="session")
def cli():
    """Runs the built tool; returns (exit code, stdout + stderr)."""
    tool = _env_path("RATBODY_CLI")

    def run(*args):
        r = subprocess.run([str(tool), *map(str, args)], capture_output=True, text=True)
        return r.returncode, r.stdout + r.stderr

    return run
