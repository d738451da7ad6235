"""Seeds for tests and evaluations, shifted by one environment variable.

A test that draws random numbers takes its seed from `shifted_seed(n)` (or its generator from
`seeded_rng(n)`), never a bare literal. `P4_TEST_SEED_SHIFT=K` adds K to every such seed, so one machine
can run the suite on the draws another machine's floating point would have led to: a test that passes only
for one seed fails here instead of on someone else's CPU. Rostest files take the same shift with
`$(eval int(optenv('P4_TEST_SEED_SHIFT', '0')) + n)`.
"""
from __future__ import annotations

import os

import numpy as np

SEED_SHIFT_ENV = "P4_TEST_SEED_SHIFT"


def seed_shift() -> int:
    """The shift K of `P4_TEST_SEED_SHIFT` (0 when unset); a value that is not an integer is an error."""
    text = os.environ.get(SEED_SHIFT_ENV, "").strip()
    if not text:
        return 0
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"{SEED_SHIFT_ENV} must be an integer, got {text!r}") from None


def shifted_seed(n: int) -> int:
    """Seed n of a test, shifted by `P4_TEST_SEED_SHIFT`."""
    return int(n) + seed_shift()


def seeded_rng(n: int) -> np.random.Generator:
    """`np.random.default_rng` of the shifted seed n."""
    return np.random.default_rng(shifted_seed(n))
