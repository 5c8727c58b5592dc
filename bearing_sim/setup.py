from glob import glob

from setuptools import find_packages, setup

package_name = 'bearing_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', sorted(glob('config/*.yaml'))),
        ('share/' + package_name + '/rigs', sorted(glob('config/rigs/*.yaml'))),
        ('share/' + package_name + '/datasets', sorted(glob('config/datasets/*.yaml'))),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='bearing-rig maintainers',
    maintainer_email='maintainers@bearing-rig.invalid',
    description='Gearbox test-rig emulator: speed profile, multi-body bearing model, simulation '
                'node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'speed_profile = bearing_sim.speed_profile:main',
            'simulation = bearing_sim.simulation:main',
            'simulate_record = bearing_sim.simulate_record:main',
            'rig_calibrate = bearing_sim.rig_calibrate:main',
            'simulate_dataset = bearing_sim.simulate_dataset:main',
        ],
    },
)
