from setuptools import find_packages
from setuptools import setup

package_name = 'absmc_experiment'


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ABSMC maintainers',
    maintainer_email='absmc-maintainers@example.com',
    description=('Experiment vocabulary (ROS-free): scenarios, realism, the Trace, its metrics '
                 'and the metrics document.'),
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
        ],
    },
)
