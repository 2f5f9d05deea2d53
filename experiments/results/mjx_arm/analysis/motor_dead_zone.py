"""Dev-seed check of the motor read-out's zero (docs/mjx_arm.md, "What the order failures are
now"): the shipped 5-edge vector, not retrained, with the joint motor neurons' read-out zero
moved from -70 mV to each given potential (controller.MOTOR_RANGES' V low; the gripper's stays),
on 200 C-engine scenes of development seeds 558 and 559. Usage: python
experiments/results/mjx_arm/analysis/motor_dead_zone.py MV... ; its output for -70 -68 -66 is
motor_dead_zone.txt."""

import dataclasses
import sys

import numpy as np
from dev_seeds import c_engine_rates

from wormjax.controllers.base import build_controller
from wormjax.dynamics.ltc import Solver
from wormjax.tasks.arm.controller import INPUT_ENCODING, MOTOR_RANGES, arm_circuit
from wormjax.tasks.arm.env import ACTION_SIZE
from wormjax.tasks.arm.task import MjxArmTask

task = MjxArmTask.build(
    "kinematic", scenes=1, base=np.load("experiments/results/mjx_arm/stages/5-edge/best.npy")
)
x = task.initial_vector()
for low in map(float, sys.argv[1:]):
    ranges = {
        k: (v if k in ("open", "close") else (v[0], v[1], low, v[3], v[4]))
        for k, v in MOTOR_RANGES.items()
    }
    ctrl = build_controller(
        arm_circuit(), INPUT_ENCODING, ranges, ACTION_SIZE, dt_s=0.01, solver=Solver()
    )
    t = dataclasses.replace(task, controller=ctrl)  # episodes run task.base with x, not ctrl.params
    for seed, placed, order in c_engine_rates(t, x):
        print(
            f"joint motors' zero at {low} mV, seed {seed}: placed {placed:.3f}, in order {order:.3f}",
            flush=True,
        )
