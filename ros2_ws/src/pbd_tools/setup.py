from setuptools import find_packages, setup

package_name = "pbd_tools"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "README.md"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PbD maintainers",
    maintainer_email="pbd@example.org",
    description="The pbd command line and the ROS 2 graph tools of the teaching graph.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "pbd = pbd_tools.cli:main",
        ],
        # Commands of the pbd tool; pbd_learner and pbd_sim add their own to this group.
        "pbd.commands": [
            "nodes = pbd_tools.commands.nodes",
            "topics = pbd_tools.commands.topics",
            "echo = pbd_tools.commands.echo",
            "param = pbd_tools.commands.param",
            "record = pbd_tools.commands.record",
            "bag-info = pbd_tools.commands.bag_info",
            "launch = pbd_tools.commands.launch",
            "play = pbd_tools.commands.play",
            "sessions = pbd_tools.commands.sessions",
        ],
    },
)
