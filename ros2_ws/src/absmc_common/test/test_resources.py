"""The Closing base: with blocks and garbage collection release the resource."""

import gc

from absmc_common.resources import Closing


class Resource(Closing):
    def __init__(self, log, fail=False):
        self.log, self.fail = log, fail

    def close(self):
        self.log.append('closed')
        if self.fail:
            raise RuntimeError('pybullet is gone')


def test_with_block_and_collection_close():
    log = []
    with Resource(log) as resource:
        assert isinstance(resource, Resource) and log == []
    assert log == ['closed']
    del resource
    gc.collect()
    assert log == ['closed', 'closed']        # again when collected: close() must be idempotent


def test_a_failing_close_at_collection_is_swallowed():
    log = []
    Resource(log, fail=True)
    gc.collect()
    assert log == ['closed']
