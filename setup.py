from setuptools import find_packages, setup

package_name = 'fold_planner'

# Executables: one 'name = module:function' line each. install_ament_python.sh
# also copies every one to $VENV/lib/fold_planner/ (where `ros2 run` looks).
console_scripts = [
    'fold_planner_node = fold_planner.ros.node:main',
]

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='fold_planner developers',
    maintainer_email='dev@fold-planner.local',
    description='Simplex-tree kinematics and motion planning of foldable objects '
                '(rigid origami) for ROS 2',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': console_scripts,
    },
)
