import numpy as np
import pytest

from helpers import ARM, FOLDED  # noqa: F401


@pytest.fixture
def rng():
    return np.random.default_rng(1234)
