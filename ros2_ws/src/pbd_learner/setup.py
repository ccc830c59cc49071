from glob import glob

from setuptools import find_packages, setup

package_name = 'pbd_learner'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='PbD maintainers',
    maintainer_email='pbd@example.org',
    description='Incremental feature set refinement for programming by demonstration.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'pbd = pbd_learner.cli:main',
            'learner = pbd_learner.nodes.learner_node:main',
        ],
        # Subcommands of the pbd tool; other packages add their own to this group.
        'pbd.commands': [
            'learn = pbd_learner.commands.learn',
            'nodes = pbd_learner.commands.nodes',
            'topics = pbd_learner.commands.topics',
            'echo = pbd_learner.commands.echo',
            'judge = pbd_learner.commands.judge',
            'answer = pbd_learner.commands.answer',
            'param = pbd_learner.commands.param',
            'subset = pbd_learner.commands.subset',
            'record = pbd_learner.commands.record',
            'bag-info = pbd_learner.commands.bag_info',
            'launch = pbd_learner.commands.launch',
        ],
    },
)
