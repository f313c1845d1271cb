"""Names the dead-code check (``make lint``: vulture) cannot see being used.

Each entry says who uses it; anything else vulture reports is dead and goes.
"""

from envs import (
    multi_uav_nav_v0,
    peer_catching,
    peer_moving,
    uav_nav_clutter,
    uav_nav_obstacles,
    uav_nav_wall,
)
from variants import mpdqn_code

# Registered by entry-point strings in envs/__init__.py (gymnasium.make / make_vec).
uav_nav_obstacles.UAVNavObstaclesEnv
uav_nav_obstacles.UAVNavObstaclesVectorEnv
uav_nav_wall.UAVNavWallEnv
uav_nav_wall.UAVNavWallVectorEnv
uav_nav_clutter.UAVNavClutterEnv
uav_nav_clutter.UAVNavClutterVectorEnv
peer_moving.PeerMovingEnv
peer_catching.PeerCatchingEnv

# Named by algo = "variants.mpdqn_code:..." in experiments/standard_mpdqn_code_choices.toml.
mpdqn_code.MPDQNUnclipped
mpdqn_code.MPDQNTerminalTimeLimit
mpdqn_code.MPDQNOUNoise
mpdqn_code.MPDQNBoth

# PettingZoo API (read by pettingzoo.test and wrappers).
multi_uav_nav_v0.MultiUAVNavEnv.np_random_seed

# A pytest fixture used through @pytest.mark.usefixtures("one_thread").
one_thread

# Stable-Baselines3 callback hooks (called by SB3's learn loop).
_on_rollout_start
_on_step

# Names the launchers replace in old gym's and MP-DQN's modules, read there by their scripts
# (tools/outside/mpdqn_goal_on_ours.py, mpdqn_platform_on_ours.py).
Monitor
GoalObservationWrapper
GoalFlattenedActionWrapper
PlatformFlattenedActionWrapper
ScaledParameterisedActionWrapper
ScaledStateWrapper
