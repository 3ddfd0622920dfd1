import numpy as np
import pytest

from flexplate.material import Material, Section


@pytest.fixture
def section():
    return Section(Material(E=1.0, nu=0.3, rho=1.0), thickness=0.01)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
