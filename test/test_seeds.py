"""Every random seed a test gives comes through project4.testing (P4_TEST_SEED_SHIFT shifts it), and real data
beside the repository is found through test/data_paths.py."""
import glob
import os
import re

import numpy as np
import pytest

from data_paths import REPO
from project4.testing import SEED_SHIFT_ENV, seed_shift, seeded_rng, shifted_seed

TEST_DIR = os.path.join(REPO, 'test')
FIXED = '# fixed scenario'   # a line that builds a scenario (a map) from a seed on purpose says so


def _python_tests():
    return [p for p in glob.glob(os.path.join(TEST_DIR, '**', '*.py'), recursive=True)
            if os.path.basename(p) != 'test_seeds.py']


@pytest.mark.parametrize('path', _python_tests(), ids=lambda p: os.path.relpath(p, TEST_DIR))
def test_no_bare_generator_seed_in_tests(path):
    with open(path) as f:
        bad = [f'{k}: {line.strip()}' for k, line in enumerate(f, 1)
               if re.search(r'default_rng\(|RandomState\(|random\.seed\(', line) and FIXED not in line]
    assert not bad, f'{path}: seeds must come from project4.testing: {bad}'


@pytest.mark.parametrize('path', sorted(glob.glob(os.path.join(TEST_DIR, 'rostest', '*.test'))),
                         ids=os.path.basename)
def test_rostest_seeds_take_the_shift(path):
    with open(path) as f:
        text = f.read()
    literal = re.findall(r'name="[\w/]*seed"\s+(?:value|default)="(\d+)"', text)
    assert not literal, f'{path}: a literal seed; use $(eval int(optenv(\'{SEED_SHIFT_ENV}\', \'0\')) + n)'


def test_the_shift_moves_every_seed(monkeypatch):
    monkeypatch.setenv(SEED_SHIFT_ENV, '3')
    assert seed_shift() == 3 and shifted_seed(4) == 7
    shifted = seeded_rng(4).random(5)
    monkeypatch.delenv(SEED_SHIFT_ENV)
    assert shifted_seed(4) == 4
    assert not np.array_equal(seeded_rng(4).random(5), shifted)      # the shift changes the draws ...
    np.testing.assert_array_equal(seeded_rng(7).random(5), shifted)  # ... to those of the shifted seed
    monkeypatch.setenv(SEED_SHIFT_ENV, 'two')
    with pytest.raises(ValueError, match=SEED_SHIFT_ENV):
        shifted_seed(1)


@pytest.mark.parametrize('path', _python_tests(), ids=lambda p: os.path.relpath(p, TEST_DIR))
def test_optional_data_is_found_through_data_paths(path):
    """Real data beside the repository is named in test/data_paths.py only, so that every test that needs it
    skips with the reason the closing line counts."""
    if os.path.basename(path) == 'data_paths.py':
        return
    with open(path) as f:
        bad = [f'{k}: {line.strip()}' for k, line in enumerate(f, 1) if re.search(r"""['"]shared['"]""", line)]
    assert not bad, f'{path}: use data_paths (SHARED_DATA, LOGS, RGBD, needs, require): {bad}'
