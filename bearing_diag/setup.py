from setuptools import find_packages, setup

package_name = 'bearing_diag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='bearing-rig maintainers',
    maintainer_email='maintainers@bearing-rig.invalid',
    description='Bearing diagnostics: spectra, envelope analysis, order tracking, fault '
                'detection.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'diagnostic = bearing_diag.diagnostic:main',
            'analyze_dataset = bearing_diag.analyze_dataset:main',
        ],
    },
)
