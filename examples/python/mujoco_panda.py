"""The Panda arm in MuJoCo as the true plant, driven by ptc's prescribed-time controller.

MuJoCo loads ``reference/panda.urdf`` with its meshes stripped (dynamics needs only the inertial
data) and the two finger joints made fixed; ``ptc.Robot`` loads the same file with the fingers
locked at 0. The script

1. checks that MuJoCo's joint-space inertia (``mj_fullM``) and bias forces (``qfrc_bias``) agree
   with ``ptc.Robot.mass_matrix`` and ``nonlinear_effects`` at random states;
2. closes the loop in MuJoCo's own stepping: every step the PTC's torque is computed from MuJoCo's
   state and applied as ``qfrc_applied`` (held over the step). MuJoCo is the true plant: the URDF's
   joint damping (0.003 N·m·s/rad), which MuJoCo applies, is not in ptc's nominal model;
3. reports where the arm is at ``τ`` against the ITC alone, for a control period that converges
   and for one that is too long.

What limits the control period: after switching (``t0 + τ − ε``) the PTC acts as the ITC with
its gains frozen at ``κ̇(τ − ε)``: stiffness ``κ̇² P`` and damping ``κ̇ D``. With the computed-torque
ITC ``P = −4``, ``D = −4`` and ``κ(t) = τ t / (τ − t)`` (τ = 2 s, ε = 0.5 s), ``κ̇ = (τ/ε)² = 16``, so
the closed loop has the rate ``κ̇·|D| = 64 /s``; a torque held for a period ``h`` is stable only while
``h·κ̇·|D|`` stays well below 2 (explicit damping), i.e. ``h`` of a few milliseconds; at 40 ms it
diverges. A longer period needs a larger ``ε`` (smaller frozen gains) or smaller ITC gains.

Run: ``python examples/python/mujoco_panda.py``.
"""

from __future__ import annotations

import pathlib
import re
from dataclasses import dataclass
from typing import Optional

import numpy as np

import ptc

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "reference" / "panda.urdf"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
Q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
GOAL = Q0 + np.array([0.5, 0.3, -0.4, 0.4, 0.5, -0.3, 0.6])
TAU, EPSILON = 2.0, 0.5
ITC = {"kind": "computed-torque", "p": -4.0, "d": -4.0, "goal": GOAL.tolist()}
MAPPING = {"kind": "fractional", "terms": [{"a": TAU, "b": 1.0, "c": 1.0}]}


def stripped_urdf(path: pathlib.Path = URDF) -> str:
    """The URDF without visual and collision elements, the finger joints fixed."""
    text = path.read_text()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision>.*?</collision>", "", text, flags=re.S)
    for j in FINGERS:
        m = re.search(rf'<joint name="{j}" type="prismatic">.*?</joint>', text, flags=re.S)
        if m:
            body = m.group(0).replace('type="prismatic"', 'type="fixed"')
            body = re.sub(r"<(limit|mimic|dynamics|axis)[^>]*/>", "", body)
            text = text.replace(m.group(0), body)
    # keep every body (no fusing of fixed joints) and the inertias as written
    return text.replace(
        "</robot>",
        '<mujoco><compiler discardvisual="true" fusestatic="false" balanceinertia="false"/></mujoco></robot>',
    )


def load():  # -> tuple[mujoco.MjModel, ptc.Robot]
    """MuJoCo's model and ptc's model of the same arm (7 joints)."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(stripped_urdf())
    robot = ptc.Robot.from_urdf(URDF, lock={j: 0.0 for j in FINGERS})
    names = [model.joint(i).name for i in range(model.njnt)]
    assert names == robot.joint_names, (names, robot.joint_names)
    return model, robot


def compare_dynamics(model, robot: ptc.Robot, samples: int = 20, seed: int = 0) -> tuple[float, float]:
    """Largest |M_mujoco − M_ptc| and |bias_mujoco − (C q̇ + g)_ptc| over random states."""
    import mujoco

    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    dm = db = 0.0
    for _ in range(samples):
        q = rng.uniform(lo, hi)
        v = rng.normal(size=model.nv)
        data.qpos[:] = q
        data.qvel[:] = v
        mujoco.mj_forward(model, data)
        M = np.zeros((model.nv, model.nv))
        if hasattr(data, "qM"):  # MuJoCo < 4: mj_fullM(m, dst, qM)
            mujoco.mj_fullM(model, M, data.qM)
        else:  # MuJoCo 4: mj_fullM(m, d, dst)
            mujoco.mj_fullM(model, data, M)
        dm = max(dm, float(np.max(np.abs(M - robot.mass_matrix(q)))))
        db = max(db, float(np.max(np.abs(data.qfrc_bias - robot.nonlinear_effects(q, v)))))
    return dm, db


@dataclass
class LoopResult:
    """Where the arm was, in MuJoCo's closed loop."""

    controller: str
    period: float
    error_at_tau: float
    error_at_end: float
    max_abs_torque: float
    t_switch: Optional[float]
    diverged: bool


def close_loop(model, robot: ptc.Robot, period: float, controller: str = "ptc", t_end: float = TAU + 1.0) -> LoopResult:
    """Steps MuJoCo with the controller's torque computed from MuJoCo's state every `period`."""
    import mujoco

    model.opt.timestep = period
    data = mujoco.MjData(model)
    data.qpos[:] = Q0
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    if controller == "itc":
        law = ptc.Itc(robot, ITC)
    else:
        law = ptc.PrescribedTime(robot, ITC, MAPPING, tau=TAU, epsilon=EPSILON)
    u = np.zeros(model.nv)
    err_tau = np.nan
    peak = 0.0
    diverged = False
    steps = int(round(t_end / period))
    for k in range(steps):
        t = data.time
        if abs(t - TAU) < 0.5 * period:
            err_tau = float(np.linalg.norm(data.qpos - GOAL))
        if not np.all(np.isfinite(data.qpos)) or np.max(np.abs(data.qvel)) > 1e3:
            diverged = True
            break
        law.torque_into(t, data.qpos, data.qvel, u)
        peak = max(peak, float(np.max(np.abs(u))))
        data.qfrc_applied[:] = u
        mujoco.mj_step(model, data)
    if np.isnan(err_tau) and not diverged and abs(data.time - TAU) < 0.5 * period:
        err_tau = float(np.linalg.norm(data.qpos - GOAL))
    err_end = float(np.linalg.norm(data.qpos - GOAL)) if not diverged else float("inf")
    st = law.status
    return LoopResult(controller, period, err_tau, err_end, peak, st.t_switch if st else None, diverged)


def main() -> None:
    model, robot = load()
    dm, db = compare_dynamics(model, robot)
    print(f"MuJoCo vs ptc.Robot at 20 random states: max |ΔM| = {dm:.2e}, max |Δbias| = {db:.2e}")
    print(f"τ = {TAU} s, ε = {EPSILON} s, ‖q0 − q_d‖ = {np.linalg.norm(Q0 - GOAL):.3f} rad")
    for ctrl, h in [("itc", 0.001), ("ptc", 0.001), ("ptc", 0.005), ("ptc", 0.04)]:
        r = close_loop(model, robot, h, ctrl)
        print(
            f"{ctrl} period {h * 1e3:5.1f} ms: ‖q − q_d‖ at τ = {r.error_at_tau:.3e} rad, at {TAU + 1} s = "
            f"{r.error_at_end:.3e} rad, peak |u| = {r.max_abs_torque:.1f} N·m"
            + (" — diverged" if r.diverged else "")
        )


if __name__ == "__main__":
    main()
