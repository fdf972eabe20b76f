import pytest

from fleet import thesis_instance


@pytest.fixture(scope="session")
def thesis_30_k1():
    return thesis_instance(30, 1, seed=3)


@pytest.fixture(scope="session")
def thesis_30_k5():
    return thesis_instance(30, 5, seed=4)
