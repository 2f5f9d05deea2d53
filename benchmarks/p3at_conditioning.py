"""Conditioning, engine agreement and skid of the skid-steer Pioneer 3-AT (issue 18, item 1).

For each contact/solver setting (``--settings``, names from :data:`SETTINGS`), runs the open-loop
reference manoeuvre (:func:`manoeuvre`: settle, forward 1.2 m, reverse turning right, reverse
turning left, stop; >= 3 m and >= 90 deg of motion) from the nominal start and from starts moved by
+-1 mm in x and y and +-0.1 deg in heading, in MuJoCo's C engine (``mujoco.rollout``) and, for the
settings in ``--mjx``, in MJX (jit once, vmapped over the 7 starts) on ``--platform``
(cpu or gpu). Reports per simulator the largest end-pose change (mm, deg) over the perturbations
(goal: <= 5 mm / 0.5 deg), the C engine vs MJX end-pose difference (goal: <= 2 cm / 2 deg), and,
in the C engine, the steady yaw rate reached against the commanded one over a few (v, w) commands,
the skid-steer track expansion chi = commanded / reached yaw rate and the longitudinal slip.
Prints a table and appends one JSON line per setting to
``experiments/results/p3at_conditioning/results.jsonl``.

Usage: python benchmarks/p3at_conditioning.py [--settings chosen soft ...] [--mjx chosen]
       [--platform cpu|gpu] [--out PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform as _platform
import time
from pathlib import Path

import numpy as np

CONTROL_DT = 0.01
"""Control period, s (the paper's 10 ms tick)."""

BASE = dict(
    wheel="sphere",
    friction=1.0,
    condim=3,
    solref=(0.02, 1.0),
    solimp=(0.9, 0.95, 0.001),
    cone="elliptic",
    timestep=0.01,
    integrator="euler",
    iterations=8,
    ls_iterations=8,
    tolerance=1e-10,
    impratio=1.0,
    armature=0.3,
    kv=30.0,
)
"""The settings of ``robots/p3at_skid/p3at.xml`` (the chosen ones): one physics step per 10 ms
control step."""

_IMPLICIT_DT5 = dict(integrator="implicitfast", timestep=0.005)
SETTINGS = {
    "chosen": {},
    "kv15": dict(kv=15.0),
    "arm0.1_kv10": dict(armature=0.1, kv=10.0),
    "dt5": dict(timestep=0.005),
    "implicitfast": dict(integrator="implicitfast"),
    "implicit_dt5_a0.1": dict(_IMPLICIT_DT5, armature=0.1, kv=20.0),
    "no_armature_dt5": dict(_IMPLICIT_DT5, armature=0.0, kv=8.0),
    "old_like_dt5": dict(
        _IMPLICIT_DT5, armature=0.0, kv=10.0, solref=(0.01, 1.0), friction=0.8, cone="pyramidal"
    ),
    "stiff": dict(solref=(0.005, 1.0)),
    "soft": dict(solref=(0.05, 1.0)),
    "pyramidal": dict(cone="pyramidal"),
    "mu0.6": dict(friction=0.6),
    "condim4": dict(condim=4),
    "capsule": dict(wheel="capsule"),
    "iter4": dict(iterations=4, ls_iterations=4),
    "impratio10": dict(impratio=10.0),
}
"""Named variations of :data:`BASE`."""

STEADY_COMMANDS = [
    (0.0, 0.5),
    (0.0, 1.0),
    (0.0, 3.4),  # spin in place at (almost) full wheel speed: the datasheet's 140 deg/s?
    (0.3, 0.3),
    (0.3, -0.5),
    (-0.3, 0.5),
    (0.5, 0.0),
    (0.7, 0.0),  # datasheet top speed
]
"""(v m/s, w rad/s) commands for the steady yaw-rate / slip measurement."""


def settings_for(name: str) -> dict:
    s = dict(BASE)
    s.update(SETTINGS[name])
    return s


def build_model(s: dict):
    """The scene (robot on a floor) with the settings ``s`` applied to every geom and the options."""
    import mujoco

    from wormjax.tasks.rover.robot import WHEEL_RADIUS_M, scene_xml_path

    spec = mujoco.MjSpec.from_file(str(scene_xml_path()))
    spec.option.timestep = s["timestep"]
    spec.option.cone = {
        "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
        "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
    }[s["cone"]]
    spec.option.integrator = getattr(mujoco.mjtIntegrator, "mjINT_" + s["integrator"].upper())
    spec.option.iterations = s["iterations"]
    spec.option.ls_iterations = s["ls_iterations"]
    spec.option.tolerance = s["tolerance"]
    spec.option.impratio = s["impratio"]
    for j in spec.joints:
        if j.name.startswith("wheel"):
            j.armature = s["armature"]
    for a in spec.actuators:
        a.gainprm[0] = s["kv"]
        a.biasprm[2] = -s["kv"]
    for g in spec.geoms:
        g.friction = [s["friction"], 0.005, 0.0001]
        g.condim = s["condim"]
        g.solref = list(s["solref"])
        g.solimp = list(s["solimp"]) + [0.5, 2.0]
        if g.name.startswith("wheel") and s["wheel"] == "capsule":
            # a capsule along the axle (y): 2 contacts per wheel, half-length 0.03 m (tyre ~0.09 m
            # wide with the caps' rounding inside the 0.497 m footprint)
            g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            g.size = [WHEEL_RADIUS_M, 0.03, 0]
            g.quat = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]
    return spec.compile()


def manoeuvre() -> np.ndarray:
    """Per-control-step wheel-speed controls (rad/s, shape (T, 4)) of the reference manoeuvre."""
    from wormjax.tasks.rover.robot import wheel_speeds

    segments = [  # (seconds, v m/s, w rad/s)
        (0.5, 0.0, 0.0),  # settle on the wheels
        (3.0, 0.4, 0.0),  # forward 1.2 m
        (0.5, 0.0, 0.0),
        (4.0, -0.3, -0.6),  # reverse, heading decreasing (w < 0)
        (4.0, -0.3, 0.6),  # reverse, heading increasing: a reverse S like the parking arc
        (1.0, 0.0, 0.0),  # stop
    ]
    rows = []
    for sec, v, w in segments:
        n = int(round(sec / CONTROL_DT))
        rows.append(np.repeat(wheel_speeds(np.float64(v), np.float64(w))[None], n, axis=0))
    return np.concatenate(rows)


def start_states(m, perturb: bool = True, start=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Initial qpos rows: nominal (x m, y m, heading deg = ``start``), then +-1 mm x, +-1 mm y,
    +-0.1 deg heading."""
    from wormjax.tasks.rover.robot import yaw_quat

    q0 = m.qpos0.copy()
    q0[0], q0[1] = start[0], start[1]
    th0 = np.deg2rad(start[2])
    q0[3:7] = yaw_quat(np.float64(th0))
    rows = [q0.copy()]
    if perturb:
        for axis, delta in ((0, 1e-3), (1, 1e-3), (2, np.deg2rad(0.1))):
            for sign in (1, -1):
                q = q0.copy()
                if axis < 2:
                    q[axis] += sign * delta
                else:
                    q[3:7] = yaw_quat(np.float64(th0 + sign * delta))
                rows.append(q)
    return np.asarray(rows)


def run_c(m, qpos_rows: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
    """C engine: final qpos of each start (``mujoco.rollout``; controls held over substeps)."""
    import mujoco
    from mujoco import rollout

    sub = int(round(CONTROL_DT / m.opt.timestep))
    d = mujoco.MjData(m)
    nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states = np.zeros((len(qpos_rows), nstate))
    for i, q in enumerate(qpos_rows):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = q
        mujoco.mj_getState(m, d, states[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    control = np.repeat(ctrl, sub, axis=0)[None].repeat(len(qpos_rows), axis=0)
    state, _ = rollout.rollout(m, d, states, control)
    return state[:, -1, 1 : 1 + m.nq]  # FULLPHYSICS state: time, qpos, qvel, ...


def run_c_trace(m, q0, ctrl):
    """C engine, one start: qpos and qvel after every control step (for the manoeuvre's extent)."""
    import mujoco

    sub = int(round(CONTROL_DT / m.opt.timestep))
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    qs, vs = [], []
    for u in ctrl:
        d.ctrl[:] = u
        for _ in range(sub):
            mujoco.mj_step(m, d)
        qs.append(d.qpos.copy())
        vs.append(d.qvel.copy())
    return np.asarray(qs), np.asarray(vs)


def run_mjx(m, qpos_rows: np.ndarray, ctrl: np.ndarray, device) -> tuple[np.ndarray, float, float]:
    """MJX: final qpos of each start (one jit, vmapped); returns it, compile s and run s."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    sub = int(round(CONTROL_DT / m.opt.timestep))
    mx = mjx.put_model(m, device=device)

    def episode(q0, controls):
        d = mjx.make_data(mx).replace(qpos=q0)

        def control_step(d, u):
            d = d.replace(ctrl=u)
            d = jax.lax.fori_loop(0, sub, lambda _, d: mjx.step(mx, d), d)
            return d, None

        d, _ = jax.lax.scan(control_step, d, controls)
        return d.qpos

    fn = jax.jit(jax.vmap(episode, in_axes=(0, None)))
    dtype = jnp.float64 if jax.config.jax_enable_x64 else jnp.float32
    q = jax.device_put(jnp.asarray(qpos_rows, dtype), device)
    u = jax.device_put(jnp.asarray(ctrl, dtype), device)
    t0 = time.perf_counter()
    compiled = fn.lower(q, u).compile()
    t1 = time.perf_counter()
    out = np.asarray(jax.block_until_ready(compiled(q, u)))
    t2 = time.perf_counter()
    return out.astype(np.float64), t1 - t0, t2 - t1


def end_spread(final_qpos: np.ndarray) -> dict:
    """Largest end-pose change (mm, deg) of the perturbed starts against the nominal (row 0)."""
    from wormjax.tasks.rover.robot import pose

    p = pose(final_qpos)
    dxy = np.linalg.norm(p[1:, :2] - p[0, :2], axis=-1) * 1e3
    dth = np.rad2deg(np.abs(np.angle(np.exp(1j * (p[1:, 2] - p[0, 2])))))
    return {
        "max_dpos_mm": float(dxy.max()),
        "max_dheading_deg": float(dth.max()),
        "end_pose": [float(v) for v in p[0]],
    }


def steady_response(m, seconds: float = 4.0) -> list[dict]:
    """Steady (v, w) response in the C engine: reached / commanded yaw rate, chi, slip."""
    import mujoco

    from wormjax.tasks.rover.robot import TRACK_M, WHEEL_RADIUS_M, heading_rad, wheel_speeds

    sub = int(round(CONTROL_DT / m.opt.timestep))
    n = int(round(seconds / CONTROL_DT))
    rows = []
    for v, w in STEADY_COMMANDS:
        d = mujoco.MjData(m)
        d.ctrl[:] = wheel_speeds(np.float64(v), np.float64(w))
        yaws, xy, wl, wr = [], [], [], []
        for _ in range(n):
            for _ in range(sub):
                mujoco.mj_step(m, d)
            yaws.append(heading_rad(d.qpos))
            xy.append(d.qpos[:2].copy())
            wl.append(d.qvel[6:8].mean())  # wheel joint speeds: fl, rl, fr, rr
            wr.append(d.qvel[8:10].mean())
        h = n // 2
        yaws = np.unwrap(yaws)[h:]
        xy = np.asarray(xy)[h:]
        t = CONTROL_DT * (len(yaws) - 1)
        yaw_rate = (yaws[-1] - yaws[0]) / t
        step = np.diff(xy, axis=0) / CONTROL_DT
        fwd = float(np.mean(step[:, 0] * np.cos(yaws[:-1]) + step[:, 1] * np.sin(yaws[:-1])))
        wl_m, wr_m = float(np.mean(wl[h:])), float(np.mean(wr[h:]))
        wheel_yaw = WHEEL_RADIUS_M * (wr_m - wl_m) / TRACK_M  # yaw rate if no skid
        wheel_v = WHEEL_RADIUS_M * (wr_m + wl_m) / 2
        rows.append(
            {
                "v_cmd": v,
                "w_cmd": w,
                "v_reached": fwd,
                "w_reached": float(yaw_rate),
                "w_ratio": float(yaw_rate / w) if w else None,
                "chi": float(wheel_yaw / yaw_rate) if w and abs(yaw_rate) > 1e-6 else None,
                "long_slip": float(1 - fwd / wheel_v) if abs(wheel_v) > 1e-3 else None,
                "wheel_track_ratio": float(wheel_yaw / w) if w else None,
            }
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settings", nargs="+", default=list(SETTINGS))
    parser.add_argument("--mjx", nargs="*", default=["chosen"], help="settings also run in MJX")
    parser.add_argument("--platform", default="cpu", help="JAX platform for MJX (cpu or gpu)")
    parser.add_argument("--no-steady", action="store_true")
    parser.add_argument(
        "--start", nargs=3, type=float, default=[0.0, 0.0, 0.0], help="nominal x m, y m, deg"
    )
    parser.add_argument("--x64", action="store_true", help="MJX in float64 (default float32)")
    parser.add_argument(
        "--matmul-precision",
        default="highest",
        help="jax_default_matmul_precision for MJX (GPUs default to TF32 otherwise)",
    )
    parser.add_argument("--out", default="experiments/results/p3at_conditioning/results.jsonl")
    args = parser.parse_args()

    import jax
    import mujoco

    if args.x64:
        jax.config.update("jax_enable_x64", True)
    jax.config.update("jax_default_matmul_precision", args.matmul_precision)
    from wormjax.tasks.rover.robot import heading_rad

    device = jax.devices(args.platform)[0]
    ctrl = manoeuvre()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    header = (
        f"{'setting':<20} {'C dpos mm':>9} {'C dth deg':>9} {'MJX dpos':>9} {'MJX dth':>8} "
        f"{'C-MJX cm':>8} {'C-MJX deg':>9} {'w ratio':>14} {'chi':>10} {'path m':>6} "
        f"{'turn deg':>8} {'C s/s':>6}"
    )
    print(header)
    for name in args.settings:
        s = settings_for(name)
        m = build_model(s)
        q = start_states(m, start=args.start)
        t0 = time.perf_counter()
        c_final = run_c(m, q, ctrl)
        c_wall = time.perf_counter() - t0
        c = end_spread(c_final)
        qs, _ = run_c_trace(m, q[0], ctrl)
        path = float(np.sum(np.linalg.norm(np.diff(qs[:, :2], axis=0), axis=-1)))
        turn = float(np.rad2deg(np.sum(np.abs(np.diff(np.unwrap(heading_rad(qs)))))))
        rec = {
            "setting": name,
            "start": list(args.start),
            "settings": s,
            "control_dt": CONTROL_DT,
            "manoeuvre_s": len(ctrl) * CONTROL_DT,
            "path_m": path,
            "turn_deg": turn,
            "stable": bool(np.isfinite(c_final).all() and path < 10 and turn < 1000),
            "c": c,
            "c_sim_s_per_wall_s_7starts": len(ctrl) * CONTROL_DT * len(q) / c_wall,
        }
        if name in (args.mjx or []):
            x_final, compile_s, run_s = run_mjx(m, q, ctrl, device)
            x = end_spread(x_final)
            dp = np.array(c["end_pose"]) - np.array(x["end_pose"])
            rec["mjx"] = dict(x, compile_s=compile_s, run_s=run_s)
            rec["c_vs_mjx"] = {
                "dpos_cm": float(np.hypot(dp[0], dp[1]) * 100),
                "dheading_deg": float(np.rad2deg(abs(np.angle(np.exp(1j * dp[2]))))),
            }
        if not args.no_steady:
            rec["steady"] = steady_response(m)
        rec.update(
            device=str(device),
            platform=args.platform,
            mjx_x64=args.x64,
            matmul_precision=args.matmul_precision,
            host=_platform.node(),
            cpu_count=os.cpu_count(),
            mujoco=mujoco.__version__,
            jax=jax.__version__,
            time=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        )
        ratios = [r["w_ratio"] for r in rec.get("steady", []) if r["w_ratio"] is not None]
        chis = [r["chi"] for r in rec.get("steady", []) if r["chi"] is not None]
        rng = lambda v: f"{min(v):.2f}-{max(v):.2f}" if v else "-"
        mj = rec.get("mjx", {})
        cm = rec.get("c_vs_mjx", {})
        fmt = lambda v, f: format(v, f) if v is not None else "-"
        print(
            f"{name:<20} {c['max_dpos_mm']:9.3f} {c['max_dheading_deg']:9.4f} "
            f"{fmt(mj.get('max_dpos_mm'), '9.3f'):>9} {fmt(mj.get('max_dheading_deg'), '8.4f'):>8} "
            f"{fmt(cm.get('dpos_cm'), '8.3f'):>8} {fmt(cm.get('dheading_deg'), '9.3f'):>9} "
            f"{rng(ratios):>14} {rng(chis):>10} {path:6.2f} {turn:8.1f} "
            f"{rec['c_sim_s_per_wall_s_7starts']:6.0f}",
            flush=True,
        )
        with out.open("a") as f:
            f.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
