"""PAMDP-Bench environments: hybrid-action, sparse-reward, goal-conditioned UAV navigation.

Importing ``envs`` registers the single-agent envs under the ``PAMDP`` namespace::

    import gymnasium as gym
    import envs  # noqa: F401

    env = gym.make("PAMDP/UAVNav-v0")
    vec = gym.make_vec("PAMDP/UAVNav-v0", num_envs=64, vectorization_mode="vector_entry_point")

The multi-UAV PettingZoo env is ``envs.multi_uav_nav_v0.parallel_env()``.
"""

from __future__ import annotations

import gymnasium as gym

MAX_EPISODE_STEPS = 100

# id -> (module, env class, vector env class); ids are public: bump the version on any change
# of dynamics, reward or spaces.
ENV_IDS: dict[str, tuple[str, str, str]] = {
    "PAMDP/UAVNav-v0": ("envs.uav_nav", "UAVNavEnv", "envs.vector:UAVNavVectorEnv"),
    "PAMDP/UAVNavObstacles-v0": (
        "envs.uav_nav_obstacles",
        "UAVNavObstaclesEnv",
        "envs.uav_nav_obstacles:UAVNavObstaclesVectorEnv",
    ),
    "PAMDP/UAVNavWall-v0": (
        "envs.uav_nav_wall",
        "UAVNavWallEnv",
        "envs.uav_nav_wall:UAVNavWallVectorEnv",
    ),
    "PAMDP/UAVNavClutter-v0": (
        "envs.uav_nav_clutter",
        "UAVNavClutterEnv",
        "envs.uav_nav_clutter:UAVNavClutterVectorEnv",
    ),
}


def _register() -> None:
    for env_id, (module, cls, vector_entry_point) in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=f"{module}:{cls}",
            vector_entry_point=vector_entry_point,
            max_episode_steps=MAX_EPISODE_STEPS,
        )


_register()
