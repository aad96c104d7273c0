"""Private APIs of pinned libraries: a change fails loudly, naming the pinned version.

absmc_ros.sim_time uses rclpy's ``Node._time_source``; absmc_bringup.bag_writer writes
into rosbags' McapWriter state. Both check what they use; these tests pin the versions
and show that the checks fail with a message that names them.
"""

from importlib.metadata import version
from pathlib import Path
import re

import pytest
import rclpy
from rclpy.node import Node
from rosbags.rosbag2.enums import CompressionMode
from rosbags.rosbag2.storage_mcap import McapWriter

from absmc_bringup.bag_writer import BagWriteError, check_mcap_writer_api, PINNED_ROSBAGS
from absmc_common.errors import AbsmcError
from absmc_ros.sim_time import PINNED_RCLPY, time_source

ROOT = Path(__file__).resolve().parents[1]


def _pinned(package):
    match = re.search(rf'^{re.escape(package)}(\[[^\]]*\])?==(\S+)$',
                      (ROOT / 'requirements.txt').read_text(), re.MULTILINE)
    return match.group(2)


def test_the_guards_name_the_versions_in_requirements():
    assert PINNED_RCLPY == _pinned('ros-jazzy-rclpy') == version('ros-jazzy-rclpy')
    assert PINNED_ROSBAGS == _pinned('rosbags') == version('rosbags')


def test_rclpy_node_time_source_is_there_and_its_loss_is_named():
    rclpy.init()
    try:
        node = Node('version_guard')
        try:
            source = time_source(node)
            assert source.ros_time_is_active is False
            node._time_source = None   # as a future rclpy without the attribute would be
            with pytest.raises(AbsmcError, match=r'Node\._time_source is gone; .* rclpy 7\.1\.6'):
                time_source(node)
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown()


def test_rosbags_mcap_writer_state_is_there_and_its_loss_is_named(tmp_path):
    (tmp_path / 'bag').mkdir()
    storage = McapWriter(tmp_path / 'bag', CompressionMode.NONE)
    try:
        check_mcap_writer_api(storage)
        del storage.channel_stats   # as a future rosbags without it would be
        with pytest.raises(BagWriteError, match=r'McapWriter lacks channel_stats; .* 0\.11\.9'):
            check_mcap_writer_api(storage)
    finally:
        storage.bio.close()
