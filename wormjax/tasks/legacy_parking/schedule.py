"""The legacy closed loop's timing, computed once on the host: the start pulse, the command syncs
and their delayed slots, and the trace points' steps (every float32 clock comparison of the
authors' loop is state independent; shared/reference/README.md, "The legacy kinematic rover")."""

from __future__ import annotations

from dataclasses import dataclass, field

import jax
import numpy as np

from wormjax.tasks.legacy_parking.trace import ReferenceTrace

__all__ = ["DT_S", "PULSE_ON_MV", "PULSE_OFF_MV", "ParkSchedule", "park_schedule"]

DT_S = 0.01
"""The authors' tick, s."""
PULSE_ON_MV = -20.0
PULSE_OFF_MV = -70.0
_PULSE_WINDOW_S = (0.1, 0.3)
_SYNC_PERIOD_S = 0.1
_SPEED_DELAY_S = 0.15
_TURN_DELAY_S = 0.10
_N_SLOTS = 4  # command ring: the delays (<= 0.15 s) span at most two syncs (0.11 s apart)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ParkSchedule:
    """Per-step timing of the closed loop, precomputed in float32 on the host (a pytree of arrays).

    Attributes:
        t_after_s: Loop time after each step's increment, s, shape (time,).
        pulse_mv: Potential forced on the pulse neuron each step, mV, shape (time,).
        sync: Whether each step ends with a sync, shape (time,).
        sync_slot: Queue slot a sync writes its commands to (-1: no sync), shape (time,).
        apply_v_slot: Queue slot whose speed command takes effect at each step, or -1, (time,).
        apply_w_slot: Same for the turn command, (time,).
        point: Trace point scored at each step, or -1, shape (time,).
        point_xy_m: Trace positions, m, shape (points, 2).
        point_theta_rad: Trace headings, rad, shape (points,).
        point_has_theta: Whether a point scores the heading, shape (points,).
        n_slots: Size of the command queue ring (static).
    """

    t_after_s: jax.Array
    pulse_mv: jax.Array
    sync: jax.Array
    sync_slot: jax.Array
    apply_v_slot: jax.Array
    apply_w_slot: jax.Array
    point: jax.Array
    point_xy_m: jax.Array
    point_theta_rad: jax.Array
    point_has_theta: jax.Array
    n_slots: int = field(metadata=dict(static=True), default=4)

    @property
    def n_steps(self) -> int:
        return int(self.t_after_s.shape[0])


def park_schedule(trace: ReferenceTrace, n_steps: int | None = None) -> ParkSchedule:
    """Precompute the closed loop's float32 clocks exactly as the authors' code runs them.

    Args:
        trace: Reference trajectory; its points are scored in order.
        n_steps: Number of steps; default: up to the step that scores the last point.

    Returns:
        The schedule (NumPy arrays, moved to the device on first use).
    """
    if n_steps is not None and n_steps < 1:
        raise ValueError(f"park_schedule: n_steps must be >= 1, got {n_steps}.")
    f32 = np.float32
    dt = f32(DT_S)
    # Default: until the last point is scored (float32 drift is far below the 100-step margin).
    limit = n_steps if n_steps is not None else int(max(trace.t_s[-1], 0.0) / DT_S) + 100
    t = f32(0.0)  # loop time at the start of a step
    counter = f32(0.0)  # sync counter
    clock = f32(0.0)  # the rover's own clock
    # FIFO queues of (due time, slot). Comparisons are float32 values against double constants,
    # as in the authors' C++ (float compared with a double literal).
    queue_v: list[tuple[float, int]] = []
    queue_w: list[tuple[float, int]] = []
    rows: dict[str, list] = {k: [] for k in ("t", "pulse", "sync", "slot", "av", "aw", "pt")}
    n_syncs, next_point, k = 0, 0, 0
    while k < limit:
        lo, hi = _PULSE_WINDOW_S
        rows["pulse"].append(PULSE_ON_MV if lo <= float(t) <= hi else PULSE_OFF_MV)
        clock = f32(clock + dt)
        for queue, key in ((queue_v, "av"), (queue_w, "aw")):
            rows[key].append(queue.pop(0)[1] if queue and float(clock) >= queue[0][0] else -1)
        if float(counter) >= _SYNC_PERIOD_S:
            counter = f32(0.0)
            slot = n_syncs % _N_SLOTS
            if any(s == slot for _, s in queue_v + queue_w):
                raise RuntimeError("park_schedule: command ring too small for the delays")
            queue_v.append((float(f32(clock + f32(_SPEED_DELAY_S))), slot))
            queue_w.append((float(f32(clock + f32(_TURN_DELAY_S))), slot))
            rows["sync"].append(True)
            rows["slot"].append(slot)
            n_syncs += 1
        else:
            rows["sync"].append(False)
            rows["slot"].append(-1)
        counter = f32(counter + dt)
        t = f32(t + dt)
        rows["t"].append(t)
        if next_point < trace.n_points and float(t) >= trace.t_s[next_point]:
            rows["pt"].append(next_point)
            next_point += 1
        else:
            rows["pt"].append(-1)
        k += 1
        if n_steps is None and next_point == trace.n_points:
            break
    return ParkSchedule(
        t_after_s=np.asarray(rows["t"], np.float32),
        pulse_mv=np.asarray(rows["pulse"], np.float32),
        sync=np.asarray(rows["sync"], bool),
        sync_slot=np.asarray(rows["slot"], np.int32),
        apply_v_slot=np.asarray(rows["av"], np.int32),
        apply_w_slot=np.asarray(rows["aw"], np.int32),
        point=np.asarray(rows["pt"], np.int32),
        point_xy_m=np.asarray(trace.xy_m, np.float64),
        point_theta_rad=np.asarray(trace.theta_rad, np.float64),
        point_has_theta=np.asarray(trace.has_theta, bool),
        n_slots=_N_SLOTS,
    )
