"""The launcher that runs MP-DQN's Platform script on our env
(tools/outside/mpdqn_platform_on_ours.py): gym-platform's action space until the flattening
wrapper's stand-in gives the script's agent the wrapped one, our PAMDP/Platform-v0's steps with
the chosen parameter mapped to its bounds, options it cannot serve refused, and the stamp's
SHA-256 the one the importer computes (old gym is not needed: gymnasium's spaces stand in)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401
from benchmark import experiments, outside
from benchmark.provenance import training_code_digest
from tools.outside import mpdqn_platform_on_ours as launcher
from tools.outside.mpdqn_platform_on_ours import OursPlatform, flattened

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "tools" / "outside" / "mpdqn_platform_on_ours.py"
REFERENCE = ROOT / "tests" / "envs" / "data" / "platform_reference.json"


def adapter() -> OursPlatform:
    return OursPlatform(gymnasium.spaces)


def test_the_spaces_are_gym_platforms_then_the_scripts_after_its_wrappers() -> None:
    env = adapter()
    k, params = env.action_space
    assert k.n == 3 and [float(p.high[0]) for p in params] == list(launcher.HIGH)
    assert all(p.shape == (1,) and p.low[0] == 0.0 for p in params)
    ours = gymnasium.make("PAMDP/Platform-v0").action_space[1]
    assert [float(p.high[0]) for p in ours] == list(launcher.HIGH)  # the bounds we clip to
    obs, substeps = env.observation_space
    assert obs.shape == (9,) and (obs.low == -1).all() and (obs.high == 1).all()
    assert substeps.n == launcher.MAX_SUBSTEPS
    k, *scaled = flattened(env).action_space
    assert k.n == 3 and all(p.shape == (1,) and p.low[0] == -1 and p.high[0] == 1 for p in scaled)


def test_the_scripts_initial_parameters_are_standard_mpdqns_passthrough() -> None:
    """run_platform_pdqn.py scales [3, 10, 400] with the env's raw bounds; the result is the
    passthrough bias our standard_mpdqn file sets."""
    env = adapter()
    initial = [3.0, 10.0, 400.0]
    for a in range(env.action_space.spaces[0].n):
        box = env.action_space.spaces[1].spaces[a]
        initial[a] = float(2.0 * (initial[a] - box.low[0]) / (box.high[0] - box.low[0]) - 1.0)
    (run,) = [r for r in experiments.load("standard_mpdqn").runs if r.label == "MP-DQN (Platform)"]
    np.testing.assert_allclose(initial, run.algo_config.passthrough_bias, rtol=1e-7)


def test_a_recorded_episode_replays_through_the_adapter() -> None:
    """gym-platform's recorded scripted run to the end of the level (episode 10), its actions
    sent in the script's [-1, 1] scale: the same length and return, done at the end, kept as
    Monitor kept it."""
    (episode,) = [e for e in json.loads(REFERENCE.read_text())["episodes"] if e["episode"] == 10]
    env = flattened(adapter())
    env.seed(episode["env_seed"])
    env.reset()
    done, steps = False, 0
    for step in episode["steps"]:
        k, real = step["action"]
        params = [np.zeros(1), np.zeros(1), np.zeros(1)]
        params[k] = np.array([2 * real[k][0] / launcher.HIGH[k] - 1])
        (_, substeps), _, done, _ = env.step((k, params))
        steps += 1
        assert substeps == step["substeps"]
    assert done and steps == episode["length"]
    assert env.get_episode_rewards() == [pytest.approx(episode["return"], rel=1e-6)]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--title", "T", "--save-dir", "o", "--visualise", "False"], "give --seed"),
        (["--seed", "0", "--visualise", "False"], "give --title, --save-dir"),
        (["--seed", "0", "--title", "T", "--save-dir", "o"], "give --visualise False"),
        (["--seed", "0", "--title", "T", "--save-dir", "o", "--visualise", "True"], "--visualise"),
    ],
)
def test_options_the_adapter_cannot_serve_are_refused(options: list[str], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        launcher.check_options(options)


def test_the_stamps_sha256_is_the_importers_for_platform() -> None:
    files = outside.MP_DQN_ON_OURS.tasks["platform"].launcher
    assert [p.relative_to(ROOT).as_posix() for p in launcher.CODE] == list(files)
    assert launcher.code_sha256() == outside.launcher_sha256(files)


FAKE_GYM = """
import gymnasium.spaces as spaces
def make(env_id):
    raise AssertionError("the launcher should have built Platform-v0")
"""
FAKE_SCRIPT = """
import os, sys, json
import numpy as np
import gym, gym_platform
from gym.wrappers import Monitor
from common.platform_domain import PlatformFlattenedActionWrapper
from common.wrappers import ScaledStateWrapper, ScaledParameterisedActionWrapper
env = gym.make("Platform-v0")
initial = [3., 10., 400.]
for a in range(env.action_space.spaces[0].n):
    box = env.action_space.spaces[1].spaces[a]
    initial[a] = float(2. * (initial[a] - box.low[0]) / (box.high[0] - box.low[0]) - 1.)
env = ScaledStateWrapper(env)
env = PlatformFlattenedActionWrapper(env)
env = ScaledParameterisedActionWrapper(env)
env = Monitor(env, directory=os.path.join("out", "T", "0"), video_callable=False)
env.seed(10)
(obs, substeps), done = env.reset(), False
while not done:
    done = env.step((0, [np.array([-1.0]), np.zeros(1), np.zeros(1)]))[2]
json.dump({"type": type(env).__name__, "argv": sys.argv[1:], "initial": initial,
           "spaces": len(env.action_space.spaces), "returns": env.get_episode_rewards(),
           "monitor_dir": os.path.isdir("out/T/0")}, open("out/result.json", "w"))
"""


def test_the_launcher_hands_the_unchanged_script_our_env_and_stamps_the_run(
    tmp_path: Path,
) -> None:
    """A stand-in for MP-DQN (a script that builds gym-platform's env and wrappers as
    run_platform_pdqn.py does, over stand-in gym, gym_platform and common modules) run through
    the launcher as a script: the script reads gym-platform's bounds, then steps OursPlatform
    with the wrapped space (run(0) until the episode ends, near no progress), Monitor's folder is
    made, and the stamp names the launcher's code SHA-256 and the training-code digest."""
    mp_dqn = tmp_path / "mp_dqn"
    for name, text in {
        "gym/__init__.py": FAKE_GYM,
        "gym/spaces.py": "from gymnasium.spaces import *\n",
        "gym/wrappers.py": "def Monitor(env, **kw):\n    raise AssertionError('replaced')\n",
        "gym_platform/__init__.py": "",
        "common/__init__.py": "",
        "common/wrappers.py": "ScaledParameterisedActionWrapper = ScaledStateWrapper = None\n",
        "common/platform_domain.py": "PlatformFlattenedActionWrapper = None\n",
        launcher.SCRIPT: FAKE_SCRIPT,
    }.items():
        (mp_dqn / name).parent.mkdir(parents=True, exist_ok=True)
        (mp_dqn / name).write_text(text)
    options = ["--seed", "0", "--title", "T", "--save-dir", "out", "--visualise", "False"]
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--mp-dqn", str(mp_dqn), *options],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    assert result["type"] == "OursPlatform" and result["argv"] == options
    assert result["monitor_dir"] and result["spaces"] == 4
    assert result["initial"] == pytest.approx([-0.8, -0.9722222222222222, 0.8604651162790697])
    (ret,) = result["returns"]
    assert 0.0 <= ret < 0.1  # run(0) goes nowhere
    stamp = json.loads((tmp_path / "out" / "T" / "T0.launcher.json").read_text())
    assert stamp["sha256"] == launcher.code_sha256()
    assert stamp["training_code_digest"] == training_code_digest()
    assert stamp["launcher"] == "tools/outside/mpdqn_platform_on_ours.py"
    assert stamp["options"] == options


def test_the_launcher_exits_non_zero_naming_what_is_wrong(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--mp-dqn", str(tmp_path), "--seed", "0"],
        capture_output=True,
        text=True,
    )
    assert done.returncode != 0 and "no run_platform_pdqn.py there" in done.stderr
    assert list(tmp_path.iterdir()) == []
