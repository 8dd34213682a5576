"""A Gymnasium environment on the MuJoCo walker (needs the ``[gym]`` extra).

Importing this package registers ``walker_mj/Walker-v0``, so
``gymnasium.make("walker_mj/Walker-v0", render_mode="rgb_array")`` works too.
"""

try:
    import gymnasium
except ModuleNotFoundError as exc:
    if exc.name != "gymnasium":
        raise
    raise ImportError(
        "walker_mj.WalkerEnv needs Gymnasium, the [gym] extra: pip install walker_mj[gym]", name="gymnasium"
    ) from exc

from walker_mj.env.walker_env import WalkerEnv  # noqa: E402

ENV_ID = "walker_mj/Walker-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="walker_mj.env.walker_env:WalkerEnv")

__all__ = ["ENV_ID", "WalkerEnv"]
