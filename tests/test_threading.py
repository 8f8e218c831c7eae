"""lubdem puts Numba's OpenMP threading layer first unless the user chose one."""

import json
import os
import subprocess
import sys

import pytest

PROBE = """
import json, numba, numpy as np
import lubdem
from lubdem.integrate import advance_parallel
n = 8
a = [np.zeros((n, 3)) for _ in range(5)]
advance_parallel(*a, np.ones(n), np.ones(n), 1e-3, np.zeros(3), np.zeros(3), a[0].copy(), 2)
print(json.dumps({"priority": numba.config.THREADING_LAYER_PRIORITY,
                  "layer": numba.threading_layer()}))
"""


def probe(**env_extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING_LAYER")}
    env.update(env_extra)
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def omp_available():
    try:
        from numba.np.ufunc import omppool  # noqa: F401
    except ImportError:
        return False
    return True


def test_openmp_comes_first_by_default():
    got = probe()
    assert got["priority"] == ["omp", "tbb", "workqueue"]
    if omp_available():
        assert got["layer"] == "omp"


@pytest.mark.parametrize("name, value", [("NUMBA_THREADING_LAYER_PRIORITY", "workqueue omp tbb"),
                                         ("NUMBA_THREADING_LAYER", "workqueue")])
def test_a_layer_the_user_chose_is_kept(name, value):
    got = probe(**{name: value})
    assert got["layer"] == "workqueue"
