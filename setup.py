from glob import glob

from setuptools import setup

package_name = 'g25_monitor'

setup(
    name=package_name,
    version='0.1.0',
    packages=['g25_dynamics', 'g25_fatigue', 'g25_io', 'g25_monitor', 'g25_monitor.commands',
              'g25_monitor.nodes'],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    # Versions are pinned in requirements.txt, the one place they are fixed.
    install_requires=['numpy', 'scipy', 'PyYAML', 'matplotlib', 'tqdm', 'numba', 'mcap', 'rosbags',
                      'lz4', 'threadpoolctl', 'backports.zstd; python_version < "3.14"',
                      'dask[distributed]', 'pyarrow'],
    zip_safe=True,
    maintainer='G25 monitor developers',
    maintainer_email='g25-monitor@example.com',
    description='Real-time structural dynamics and online fatigue monitoring of the G25 gangway.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'simulator_node = g25_monitor.nodes.simulator_node:main',
            'fatigue_node = g25_monitor.nodes.fatigue_node:main',
            'monitor = g25_monitor.nodes.monitor:main',
            'g25 = g25_monitor.cli:main',
        ],
    },
)
