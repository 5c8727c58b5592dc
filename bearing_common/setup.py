from setuptools import find_packages, setup

package_name = 'bearing_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='bearing-rig maintainers',
    maintainer_email='maintainers@bearing-rig.invalid',
    description='Leaf package of the bearing rig: bearing catalog, units and constants, node '
                'helpers.',
    license='Apache-2.0',
)
