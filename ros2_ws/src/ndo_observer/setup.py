from setuptools import find_packages
from setuptools import setup

package_name = 'ndo_observer'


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
    description='Nonlinear disturbance observer node: publishes the disturbance estimate.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'ndo_node = ndo_observer.ndo_node:main',
        ],
        # The built-in observer, registered as any plugin is (ndo_observer.registry).
        'ndo_observer.observers': [
            'ndo = ndo_observer.observer:NonlinearDisturbanceObserver',
            'eso = ndo_observer.eso:ExtendedStateObserverPair',
        ],
    },
)
