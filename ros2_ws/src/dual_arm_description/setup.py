from glob import glob
import os

from setuptools import find_packages
from setuptools import setup

package_name = 'dual_arm_description'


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
        (os.path.join('share', package_name, 'urdf'), _files('urdf/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ABSMC maintainers',
    maintainer_email='absmc-maintainers@example.com',
    description='The dual-arm robot description: URDF generator, limits, postures, motors.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
        ],
    },
)
