"""Write the pinocchio forward kinematics the test suite checks 6-D goals against.

    .venv/bin/python tools/pinocchio_frames.py [--poses 12] [--seed 23]

For each test arm in tests/kinematics/data/ (URDFs written for the tests, used to tune
nothing), seeded random joint values inside the limits and pinocchio's placement of the arm's
default tip at each: position and rotation. Written to tests/kinematics/data/
pinocchio_frames.json with pinocchio's version and the seed, so that the suite, which runs
without pinocchio, checks servokin's forward kinematics and its 6-D answers against numbers an
independent implementation made (tests/kinematics/test_orientation_heldout.py).
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from servokin.kinematics import load_arm  # noqa: E402

DATA = ROOT / "tests" / "kinematics" / "data"
ARMS = ("six_offset", "six_spherical", "seven")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=12)
    parser.add_argument("--seed", type=int, default=23)
    args = parser.parse_args(argv)
    import pinocchio as pin

    out = {"pinocchio": pin.__version__, "seed": args.seed, "arms": {}}
    for name in ARMS:
        path = DATA / f"{name}.urdf"
        arm = load_arm(path)
        chain = arm.chain()
        model = pin.buildModelFromUrdf(str(path))
        data = model.createData()
        frame = model.getFrameId(chain.tip_name)
        rng = random.Random(f"{args.seed}/{name}")
        poses = []
        for _ in range(args.poses):
            q = [rng.uniform(lo, hi) for lo, hi in zip(chain.lower, chain.upper)]
            config = pin.neutral(model)
            for joint, value in zip(chain.joint_names, q):
                config[model.joints[model.getJointId(joint)].idx_q] = value
            pin.framesForwardKinematics(model, data, config)
            placement = data.oMf[frame]
            poses.append({"q": q, "position": placement.translation.tolist(),
                          "rotation": placement.rotation.tolist()})
        out["arms"][name] = {"tip": chain.tip_name, "joints": list(chain.joint_names),
                             "poses": poses}
    target = DATA / "pinocchio_frames.json"
    target.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {target.relative_to(ROOT)}: pinocchio {pin.__version__}, seed {args.seed}, "
          f"{args.poses} poses per arm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
