"""The paper's reverse parallel parking on a faithful skid-steer Pioneer 3-AT (``kind =
"mjx_parking"``).

Layers, bottom up: :mod:`~wormjax.tasks.rover.robot` (the MJCF ``robots/p3at_skid``, the wheel map
with the real track), :mod:`~wormjax.tasks.rover.street` (scenes that vary, drawn from a seed),
:mod:`~wormjax.tasks.rover.geometry`, :mod:`~wormjax.tasks.rover.sensors` (LIDAR, sonars,
odometry), :mod:`~wormjax.tasks.rover.locator` (the spot locator), :mod:`~wormjax.tasks.rover.env`
(MJX and MuJoCo's C engine behind one set of task functions), :mod:`~wormjax.tasks.rover.episodes`
(batched episodes on either simulator), :mod:`~wormjax.tasks.rover.scripted` (the scripted
reference controller), :mod:`~wormjax.tasks.rover.controller` (the three-circuit LTC controller),
:mod:`~wormjax.tasks.rover.task` (training cost and evaluation), :mod:`~wormjax.tasks.rover.viz`.
"""
