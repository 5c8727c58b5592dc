from setuptools import find_packages, setup

package_name = 'bearing_diag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['catalog/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='bearing-rig maintainers',
    maintainer_email='maintainers@bearing-rig.invalid',
    description='Bearing diagnostics, bearing catalog, MCAP recorder/player/converters.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'diagnostic = bearing_diag.diagnostic:main',
            'recorder = bearing_diag.recorder:main',
            'player = bearing_diag.player:main',
            'bag_convert = bearing_diag.bag_convert:main',
            'bag_repair = bearing_diag.bag_repair:main',
        ],
    },
)
