from glob import glob

from setuptools import find_packages, setup

PACKAGE = "hilare_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"hilare_sim.missions": ["*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Hilare2 ROS 2 team",
    maintainer_email="hilare2@example.org",
    description="The simulated Hilare2: worlds, robot profiles, laser, sonar ring, kinematics.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["sim = hilare_sim.node:main"]},
)
