"""Drive ``walker_mj.WalkerEnv`` with a user-written PD controller.

The PD law tracks the gait's joint references q2*(q1), q3*(q1) (its virtual
constraints) joint by joint, with no model: no feedback linearisation, no
gravity compensation.  It walks, but not the HZD gait's orbit: it settles on a
gait of its own (compare the periods with ``examples/env_hzd.py``).  Any policy
that maps the observation to (tau_stance, tau_swing) plugs in the same way.

    python examples/env_pd.py [--steps 20] [--kp 400] [--kd 40]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import walker_mj


def make_pd(gait, kp: float, kd: float):
    """obs -> (tau_stance, tau_swing) [N m]: PD on (q2, q3) around the gait's references."""

    def policy(obs: np.ndarray) -> np.ndarray:
        q, dq = obs[:3], obs[3:6]
        y, dy = gait.hzd.outputs(q, dq)  # y = (q2, q3) - b(s(q1)) and its rate (the seed's walker: phase q1)
        u = -kp * y - kd * dy  # u = (u2, u3) on (q2, q3)
        return np.array([-(u[0] + u[1]), u[0]])

    return policy


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20, help="touchdowns to walk (default 20)")
    ap.add_argument("--gait", default="default", help="gait whose references are tracked (default: default)")
    ap.add_argument("--kp", type=float, default=400.0, help="proportional gain [N m/rad] (default 400)")
    ap.add_argument("--kd", type=float, default=40.0, help="derivative gain [N m s/rad] (default 40)")
    args = ap.parse_args(argv)
    gait = walker_mj.load_gait(args.gait)
    env = walker_mj.WalkerEnv(gait)
    policy = make_pd(gait, args.kp, args.kd)
    obs, info = env.reset(seed=0)
    while info["steps"] < args.steps:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if info["touchdown"]:
            ev = info["touchdown_event"]
            print(f"step {ev['index']:2d}: period {ev['period']:.4f} s length {ev['step_length']:.4f} m")
        if terminated or truncated:
            break
    env.close()
    print(f"status: {info['status']} {info['message']}".rstrip() + f"; {info['steps']} steps in {info['t']:.2f} s")
    return 0 if info["status"] == "ok" and info["steps"] >= args.steps else 1


if __name__ == "__main__":
    sys.exit(main())
