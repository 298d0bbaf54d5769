"""graspsim: grasp labels from simulated grasp-and-shake trials and GraspIt!-style energies.

The package is laid out as a one-way pipeline (see README):

- ``graspsim.assets``  what MuJoCo simulates: objects (meshes, CoACD, MJCF) and the Barrett hand
- ``graspsim.learn``   the thesis' kd-tree, classifiers and precision filter (no MuJoCo)
"""

__version__ = "0.1.0"
