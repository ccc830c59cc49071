from glob import glob

from setuptools import find_packages, setup

package_name = "pbd_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"pbd_sim": ["console/static/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "README.md"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/launch", glob("launch/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PbD maintainers",
    maintainer_email="pbd@example.org",
    description=("Matching-task domain, pybullet world and simulation nodes for "
                 "programming by demonstration."),
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "world = pbd_sim.nodes.world_node:main",
            "observer = pbd_sim.nodes.observer_node:main",
            "executor = pbd_sim.nodes.executor_node:main",
            "instructor = pbd_sim.nodes.instructor_node:main",
            "proposer = pbd_sim.nodes.proposer_node:main",
            "console = pbd_sim.nodes.console_node:main",
            "perception = pbd_sim.nodes.perception_node:main",
            # a scripted teaching run with the instructor's exit status (not `pbd teach`)
            "teach = pbd_sim.nodes.teach_run:main",
        ],
        # Commands this package adds to the pbd tool (pbd_tools).
        "pbd.commands": [
            "render = pbd_sim.commands.render",
            "scene = pbd_sim.commands.scene",
            "place = pbd_sim.commands.place",
            "finish = pbd_sim.commands.finish",
            "teach = pbd_sim.commands.teach",
            "experiment = pbd_sim.commands.experiment",
            "compare = pbd_sim.commands.compare",
            "judge = pbd_sim.commands.judge",
            "execute = pbd_sim.commands.execute",
            "cancel = pbd_sim.commands.cancel",
        ],
    },
)
