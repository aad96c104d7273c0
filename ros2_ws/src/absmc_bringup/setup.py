from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

package_name = 'absmc_bringup'


def _files(pattern):
    # Globbed at build time: a new file needs a rebuild (scripts/setup.sh sees it).
    return sorted(f for f in glob(pattern) if os.path.isfile(f))


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'scenarios'), _files('scenarios/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ABSMC maintainers',
    maintainer_email='absmc-maintainers@example.com',
    description='Scenarios, offline runner and recorder that bring the ABSMC graph up.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'offline = absmc_bringup.entry_points:offline',
            'recorder = absmc_bringup.recorder_node:main',
            'prepare = absmc_bringup.entry_points:prepare',
            'sweep = absmc_bringup.entry_points:sweep',
            'tune = absmc_bringup.entry_points:tune',
            'graph_container = absmc_bringup.graph_container:main',
            'player = absmc_bringup.player_node:main',
            'foxglove_bridge = absmc_bringup.foxglove_bridge:main',
        ],
    },
)
