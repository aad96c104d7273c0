# Copyright 2025 ABSMC maintainers
# Licensed under the Apache License, Version 2.0.
"""The bag verb of the fallback `ros2`: bag info, read with rosbags (no rclpy).

Beside ros2_introspection.py.
"""

import time

from ros2_introspection import VerbError
import yaml


# --- bag -------------------------------------------------------------------------------
def _format_size(size):
    units = ('B', 'KiB', 'MiB', 'GiB', 'TiB')
    index = 0
    size = float(size)
    while size >= 1024 and index < 4:
        size /= 1024
        index += 1
    return f'{size:.{0 if index == 0 else 1}f} {units[index]}'


def _format_time(ns):
    seconds, fraction = divmod(int(ns), 1_000_000_000)
    local = time.localtime(seconds)
    date = time.strftime('%b ', local) + f'{local.tm_mday:2d}' + time.strftime(' %Y', local)
    return f'{date} {time.strftime("%H:%M:%S", local)}.{fraction:09d} ({seconds}.{fraction:09d})'


def bag_info(args):
    from pathlib import Path

    from rosbags.rosbag2 import Reader
    path = Path(args.bag_path)
    try:
        reader = Reader(path)
        reader.open()
    except Exception as error:  # rosbags raises several types for an unreadable bag
        raise VerbError(f"'{path}' is not a readable rosbag2 bag: "
                        f'{str(error).splitlines()[0] if str(error) else error!r}') from None
    try:
        # rosbags checked the bag; the file list and storage id are its metadata's own words.
        info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        files = info.get('relative_file_paths', [])
        size = sum((path / f).stat().st_size for f in files if (path / f).exists())
        # As recorded (rosbags' duration counts one more nanosecond).
        start = info['starting_time']['nanoseconds_since_epoch']
        duration = info['duration']['nanoseconds']
        indent = ' ' * 19
        lines = ['', 'Files:             ' + ('\n' + indent).join(files)]
        seconds, fraction = divmod(duration, 1_000_000_000)
        lines += [f'Bag size:          {_format_size(size)}',
                  f'Storage id:        {info.get("storage_identifier", "")}',
                  f'ROS Distro:        {reader.ros_distro or "unknown"}',
                  f'Duration:          {seconds}.{fraction:09d}s',
                  f'Start:             {_format_time(start)}',
                  f'End:               {_format_time(start + duration)}',
                  f'Messages:          {reader.message_count}']
        formats = {c.topic: getattr(c.ext, 'serialization_format', 'cdr')
                   for c in reader.connections}
        entries = [f'Topic: {name} | Type: {topic.msgtype} | Count: {topic.msgcount} | '
                   f'Serialization Format: {formats.get(name, "cdr")}'
                   for name, topic in sorted(reader.topics.items())]
        lines.append('Topic information: ' + ('\n' + indent).join(entries))
        lines += ['Service:           0', 'Service information: ']
        print('\n'.join(lines))
    finally:
        reader.close()
    return 0
