"""Gymnasium front end (optional extra `[gym]`): importing this package registers
`mbcx/PointNav-v0` (`pointnav.py`), so that

    import gymnasium
    env = gymnasium.make("simhost.gym:mbcx/PointNav-v0", motor="velocity", render_mode="rgb_array")

works without importing it first by hand (Gymnasium imports the module named before the colon).
"""

from gymnasium.envs.registration import register, registry

ENV_ID = "mbcx/PointNav-v0"

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="simhost.gym.pointnav:PointNavEnv")
