from setuptools import find_packages
from setuptools import setup

setup(
    name='example_controller',
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/example_controller']),
        ('share/example_controller', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='you',
    maintainer_email='you@example.com',
    description='An example controller plugin for the ABSMC testbed.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    # The plugin: controller_type example_p (docs/writing_a_controller.md).
    entry_points={
        'absmc_controller.controllers': ['example_p = example_controller.p:Proportional'],
    },
)
