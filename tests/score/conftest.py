"""Score tests run tiny networks: one torch thread is fastest and does not oversubscribe the
shared machine (with the default thread count and a loaded CPU these tests ran 20x slower)."""

import pytest
import torch


@pytest.fixture(autouse=True)
def one_torch_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
