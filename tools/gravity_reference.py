"""Compute the gravity torques of the shipped SO-101 and Koch with pinocchio and store them,
so that a test without pinocchio (CI) still checks ``Arm.gravity_torques`` against numbers
servokin did not compute.

For each arm: seeded random poses within the joint limits, each with no payload and with a
payload at the default tip; pinocchio's ``computeGeneralizedGravity`` on the model it builds
from the URDF itself, standard gravity (9.80665 m/s^2) along -z; the payload's share is
``-J^T (m g)`` with ``J`` pinocchio's linear frame Jacobian of the tip (its own forward
kinematics, aligned with the base frame).

    .venv/bin/python tools/gravity_reference.py      # needs the bench extra's pin
"""

from __future__ import annotations

import json
import random
import sys
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from servokin.kinematics import load_arm  # noqa: E402

OUT = ROOT / "tests" / "kinematics" / "data" / "gravity_pinocchio.json"
ARMS = (("so101-arm.toml", "so101.urdf"), ("koch-arm.toml", "koch.urdf"))
POSES = 20
PAYLOAD_KG = 0.25
SEED = 22
GRAVITY = 9.80665


def pinocchio_torques(pin, urdf: Path, names, q, tip: str, payload_kg: float) -> list[float]:
    model = pin.buildModelFromUrdf(str(urdf))
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
    data = model.createData()
    qp = pin.neutral(model)
    for i in range(1, model.njoints):
        qp[model.joints[i].idx_q] = q[names.index(model.names[i])]
    tau = np.array(pin.computeGeneralizedGravity(model, data, qp))
    if payload_kg:
        frame = model.getFrameId(tip)
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        jacobian = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        tau = tau - jacobian.T @ (payload_kg * model.gravity.linear)
    return [float(tau[model.joints[model.getJointId(n)].idx_v]) for n in names]


def main() -> int:
    import pinocchio as pin

    rng = random.Random(SEED)
    arms = []
    for arm_file, urdf_file in ARMS:
        arm = load_arm(ROOT / "calibration" / arm_file)
        names = list(arm.joint_names)
        cases = []
        for k in range(POSES):
            q = [rng.uniform(lo, hi) for lo, hi in arm.limits_rad]
            payload = PAYLOAD_KG if k % 2 else 0.0
            cases.append({"q_rad": q, "payload_kg": payload,
                          "torques_nm": pinocchio_torques(pin, ROOT / "calibration" / urdf_file,
                                                          names, q, arm.tips[0], payload)})
        arms.append({"arm": arm_file, "urdf": urdf_file, "tip": arm.tips[0],
                     "joint_names": names, "cases": cases})
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({
        "provenance": {
            "computed_by": f"pinocchio {pin.__version__} computeGeneralizedGravity, payload "
                           "as -J^T m g (getFrameJacobian, LOCAL_WORLD_ALIGNED)",
            "script": "tools/gravity_reference.py", "date": date.today().isoformat(),
            "gravity_m_s2": [0.0, 0.0, -GRAVITY], "seed": SEED},
        "arms": arms}, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {OUT.relative_to(ROOT)}: {sum(len(a['cases']) for a in arms)} cases")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
