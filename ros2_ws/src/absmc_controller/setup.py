from setuptools import find_packages
from setuptools import setup

package_name = 'absmc_controller'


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
    description='Adaptive backstepping sliding-mode controller node (and baselines).',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'controller_node = absmc_controller.controller_node:main',
        ],
        # The built-in controllers, registered as any plugin is (absmc_controller.registry);
        # this order is the order of CONTROLLER_TYPES.
        'absmc_controller.controllers': [
            'absmc = absmc_controller.builtin:Absmc',
            'absmc_no_ndo = absmc_controller.builtin:AbsmcNoNdo',
            'smc_sign = absmc_controller.builtin:SmcSign',
            'pid_rc = absmc_controller.pid_repetitive:PidRepetitive',
            'super_twisting = absmc_controller.super_twisting:SuperTwistingSmc',
            'adrc = absmc_controller.adrc:Adrc',
        ],
    },
)
