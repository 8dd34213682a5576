"""Drive ``walker_mj.WalkerEnv`` with the gait's HZD controller and walk 20 steps.

The controller works in the stance leg's seed coordinates, which is what the
environment observes; its torques u = (u2, u3) map to the action
(tau_stance, tau_swing) = (-(u2 + u3), u2).  The reset state and, at each touchdown
(the stance switch at the end of the impact), the post-switch state in the
environment's info are handed to the controller's ``on_impact``, as ``run_mujoco``
does.

    python examples/env_hzd.py [--steps 20] [--video out/env_hzd.mp4]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from walker_mj.control import controller_for
import walker_mj


def hzd_action(law, obs: np.ndarray, pending: bool) -> np.ndarray:
    """(tau_stance, tau_swing) [N m] from the scalar HZD law; passive while the touchdown is pending."""
    if pending:  # between first contact and the stance switch (the env applies impact_torque="zero" anyway)
        return np.zeros(2)
    u2, u3 = law(*obs[:6])
    return np.array([-(u2 + u3), u2])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20, help="touchdowns to walk (default 20)")
    ap.add_argument("--gait", default="default", help="gait name or file (default: default)")
    ap.add_argument("--video", default=None, help="optional mp4 of the walk (needs off-screen rendering)")
    args = ap.parse_args(argv)
    gait = walker_mj.load_gait(args.gait)
    env = walker_mj.WalkerEnv(gait, render_mode="rgb_array" if args.video else None)
    controller = controller_for(env.gait)  # the gait's HZD law on the robot the env walks
    law = controller.scalar()
    obs, info = env.reset(seed=0)
    start = info["start"]  # an episode starts from a post-impact state, as run_mujoco's walk
    controller.on_impact(np.array(start["q"]), np.array(start["dq"]))
    frames, total = [], 0.0
    while info["steps"] < args.steps:
        obs, reward, terminated, truncated, info = env.step(hzd_action(law, obs, info["contact_pending"]))
        total += reward
        if info["touchdown"]:
            ev = info["touchdown_event"]
            controller.on_impact(np.array(ev["q_plus"]), np.array(ev["dq_plus"]))
            print(
                f"step {ev['index']:2d}: t={ev['t_touchdown']:.3f} s period {ev['period']:.4f} s "
                f"length {ev['step_length']:.4f} m"
            )
        if args.video and len(frames) < info["t"] * env.metadata["render_fps"]:
            frames.append(env.render())
        if terminated or truncated:
            break
    env.close()
    print(
        f"status: {info['status']} {info['message']}".rstrip() + f"; {info['steps']} steps in {info['t']:.2f} s, "
        f"return {total:.1f}"
    )
    if args.video:
        from walker_mj.render.video import write_video

        write_video(args.video, frames, env.metadata["render_fps"], (env.height, env.width))
        print(f"video: {args.video}")
    return 0 if info["status"] == "ok" and info["steps"] >= args.steps else 1


if __name__ == "__main__":
    sys.exit(main())
