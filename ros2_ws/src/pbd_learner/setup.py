from setuptools import find_packages, setup

package_name = "pbd_learner"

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
    description="Incremental feature set refinement for programming by demonstration.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "learner = pbd_learner.nodes.learner_node:main",
        ],
        # Commands this package adds to the pbd tool (pbd_tools).
        "pbd.commands": [
            "learn = pbd_learner.commands.learn",
            "answer = pbd_learner.commands.answer",
            "subset = pbd_learner.commands.subset",
            "demos = pbd_learner.commands.demos",
        ],
    },
)
