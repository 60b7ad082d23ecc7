"""Python packaging for npfield_ros1.

Serves both catkin (``catkin_python_setup()`` in CMakeLists.txt) and pip
(``pip install -e .`` into the project venv, which also installs the ``npfield`` CLI).
"""

from setuptools import find_packages, setup

setup(
    name="npfield_ros1",
    version="0.1.0",
    description="Dynamic Neural Potential Field local planner for ROS 1 Husky robots",
    package_dir={"": "src"},
    packages=find_packages("src"),
    python_requires=">=3.8",
    entry_points={"console_scripts": ["npfield = npfield_ros1.cli:main"]},
)
