from setuptools import find_packages, setup

package_name = 'bearing_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['*.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='bearing-rig maintainers',
    maintainer_email='maintainers@bearing-rig.invalid',
    description='rosbag2-compatible MCAP bags: library, dataset loaders, recorder, player, '
                'converters, repair.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = bearing_bag.recorder:main',
            'player = bearing_bag.player:main',
            'bag_convert = bearing_bag.bag_convert:main',
            'bag_repair = bearing_bag.bag_repair:main',
        ],
    },
)
