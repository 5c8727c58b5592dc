from glob import glob

from setuptools import find_packages, setup

package_name = 'bearing_foxglove'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/layouts', glob('layouts/*.json')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='bearing-rig maintainers',
    maintainer_email='maintainers@bearing-rig.invalid',
    description='Live view of the rig in Foxglove: a foxglove_bridge (Foxglove WebSocket '
                'protocol, ros2msg schemas, raw CDR) and a Foxglove layout for one rig.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'foxglove_bridge = bearing_foxglove.foxglove_bridge:main',
        ],
    },
)
