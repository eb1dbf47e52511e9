import subprocess
import sys
from pathlib import Path

import pytest

# Make tests/reference_models.py importable as a plain module.
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session", autouse=True)
def _kernels_compiled():
    """The compiled kernels of the flexbed under test are in its cache before any test runs.

    A test of a command's output must not depend on whether some earlier test happened to fill
    the cache: on a cold one, the first compiled run announces a compile of minutes. The
    warm-up runs once, here, only if the cache does not hold the current kernels."""
    from flexbed.sim import kernel_cache

    if not kernel_cache.ready():
        print("\ntests: compiling flexbed's kernels once (cold cache)", file=sys.stderr)
        subprocess.run(kernel_cache.warm_up_command(), stdin=subprocess.DEVNULL, check=False)
