"""pytest front end for the Python module (docs/PYTHON.md): the module from build/python
(PYTHONPATH, set by the ctest Python.pytest or scripts/test.sh), the CLI from SATDEM_BINARY."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def satdem_binary():
    path = os.environ.get("SATDEM_BINARY", str(ROOT / "build" / "satdem"))
    if not os.path.exists(path):
        pytest.fail(f"the satdem binary {path} does not exist (build it, or set SATDEM_BINARY)")
    return path


@pytest.fixture(scope="session")
def cli(satdem_binary):
    def run(*args, check=True):
        r = subprocess.run([satdem_binary, *map(str, args)], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"satdem {' '.join(map(str, args))}: status {r.returncode}\n{r.stdout}{r.stderr}")
        return r
    return run


@pytest.fixture(scope="session")
def short_scenario():
    # the determinism test's input: an elastic compression of a small sample (about 1 s)
    return ROOT / "tests" / "scenario" / "short_compression.toml"
