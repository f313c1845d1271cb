"""MP-DQN's own Platform script on our env: cycraig/MP-DQN's ``run_platform_pdqn.py``
(eec13eb, MIT, © 2019 Craig Bester), its file unchanged, with ``PAMDP/Platform-v0`` where it
builds gym-platform's ``Platform-v0`` and its wrappers. The Platform half of the env change of
the comparison of their code with ours (docs/envs.md, "MP-DQN's own code on our Platform"), built
on the Goal launcher (:mod:`tools.outside.mpdqn_goal_on_ours`), whose option checks, adapter
and Monitor stand-in it reuses.

Run it in the venv of their stack with gymnasium added::

    OMP_NUM_THREADS=1 VENV/bin/python tools/outside/mpdqn_platform_on_ours.py --mp-dqn MP_DQN \\
        --seed 0 --multipass True --visualise False --title MPDQN --save-dir RESULTS/platform

``--seed``, ``--title`` and ``--save-dir`` must be given (they name the output and the stamp).
Before running the script this module replaces, in the modules the script imports from:

- ``gym.make("Platform-v0")`` by :class:`OursPlatform`, whose action space is gym-platform's
  (``(Discrete(3), Tuple(Box(1) x 3))`` in real units), which the script reads for its
  initial parameters;
- ``PlatformFlattenedActionWrapper`` by :func:`flattened`, which gives the env the space the
  script's agent sees after that wrapper and ``ScaledParameterisedActionWrapper``
  (``(Discrete(3), Box(1) x 3)`` in [-1, 1]); ``ScaledParameterisedActionWrapper`` and
  ``ScaledStateWrapper`` by the identity (:class:`OursPlatform` is the scaled env);
- ``gym.wrappers.Monitor`` by the Goal launcher's stand-in.

The stamp (``<save-dir>/<title>/<title><seed>.launcher.json``) records the SHA-256 of this
file and of the Goal launcher it builds on (:func:`code_sha256`), the training-code digest and
the options.
"""

from __future__ import annotations

import hashlib
import json
import runpy
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # run as a script: the Goal launcher is imported from here
    sys.path.insert(0, str(ROOT))

from tools.outside import mpdqn_goal_on_ours as goal  # noqa: E402

SCRIPT = "run_platform_pdqn.py"
N_FEATURES = 9
"""gym-platform's state, scaled to [-1, 1] by ScaledStateWrapper (our ``scaled=True``)."""
MAX_SUBSTEPS = 200
"""gym-platform's declared bound (``Discrete(200)``) on the sub-step count its observation
carries beside the state, as gym-goal's; the script passes the count to its agent, which does
not use it."""
HIGH = (30.0, 720.0, 430.0)
"""gym-platform's parameter bounds (run, hop, leap), all from 0 (``Constants.PARAMETERS_MAX``)."""
NAMED = ("--seed", "--title", "--save-dir")
"""The options that name the output files and the stamp: required here."""
CODE = (Path(__file__).resolve(), Path(goal.__file__).resolve())
"""This launcher's code: this file and the Goal launcher it builds on."""


def code_sha256() -> str:
    """SHA-256 of this launcher's code: the bytes of :data:`CODE`, in that order."""
    digest = hashlib.sha256()
    for path in CODE:
        digest.update(path.read_bytes())
    return digest.hexdigest()


class OursPlatform(goal.OursGoal):
    """``PAMDP/Platform-v0`` with ``scaled=True`` behind the interface ``run_platform_pdqn.py``
    uses: gym-platform's action space in real units until :func:`flattened` gives it the
    wrapped one, ``(observation, substeps)`` from ``reset()`` and ``step()``, the chosen action's
    parameter mapped from [-1, 1] to its bounds as ScaledParameterisedActionWrapper maps it
    (our env clips it to its bounds, as gym-platform does), ``done`` at termination or at the
    200-step limit (gym's TimeLimit returned done there), Monitor's record of returns, and
    Monitor's refusals (:class:`~tools.outside.mpdqn_goal_on_ours.OursGoal`)."""

    def __init__(self, spaces: Any = None) -> None:
        import gymnasium

        import envs  # noqa: F401  (registers PAMDP/Platform-v0)

        if spaces is None:
            import gym.spaces as spaces
        self.spaces = spaces
        self.env = gymnasium.make("PAMDP/Platform-v0", scaled=True)
        params = self.env.action_space[1]
        self.low = [params[i].low.astype(np.float64) for i in range(len(HIGH))]
        self.high = [params[i].high.astype(np.float64) for i in range(len(HIGH))]
        self.observation_space = spaces.Tuple(
            (
                spaces.Box(-goal._ones(N_FEATURES), goal._ones(N_FEATURES), dtype=np.float32),
                spaces.Discrete(MAX_SUBSTEPS),
            )
        )
        self.action_space = spaces.Tuple(
            (
                spaces.Discrete(len(HIGH)),
                spaces.Tuple(
                    tuple(
                        spaces.Box(
                            np.zeros(1, dtype=np.float32),
                            np.array([h], dtype=np.float32),
                            dtype=np.float32,
                        )
                        for h in HIGH
                    )
                ),
            )
        )
        self._seed: int | None = None
        self._returns: list[float] = []
        self._episode: float | None = None
        self._steps = 0


def flattened(env: OursPlatform, *args: Any, **kwargs: Any) -> OursPlatform:
    """PlatformFlattenedActionWrapper and ScaledParameterisedActionWrapper at once: the env
    takes ``(k, [p_run, p_hop, p_leap])`` with each parameter a Box(1) in [-1, 1]."""
    s = env.spaces
    env.action_space = s.Tuple(
        (s.Discrete(len(HIGH)), *(s.Box(-goal._ones(1), goal._ones(1), dtype=np.float32),) * 3)
    )
    return env


def check_options(options: list[str]) -> dict[str, str]:
    """The Goal launcher's checks (:func:`~tools.outside.mpdqn_goal_on_ours.check_options`),
    and the naming options given."""
    values = goal.check_options(options)
    missing = [name for name in NAMED if name not in values]
    if missing:
        raise ValueError(f"give {', '.join(missing)}: they name the run's files and its stamp")
    return values


def stamp(options: list[str]) -> dict[str, Any]:
    from benchmark.provenance import training_code_digest

    return {
        "launcher": Path(__file__).resolve().relative_to(ROOT).as_posix(),
        "sha256": code_sha256(),
        "code": [p.relative_to(ROOT).as_posix() for p in CODE],
        "training_code_digest": training_code_digest(),
        "options": options,
    }


def write_stamp(values: dict[str, str], options: list[str]) -> Path:
    path = goal.stamp_path(values)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(stamp(options), indent=1) + "\n")
    partial.replace(path)
    return path


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) < 2 or argv[0] != "--mp-dqn":
        sys.exit("usage: mpdqn_platform_on_ours.py --mp-dqn MP_DQN [run_platform_pdqn.py options]")
    mp_dqn, options = Path(argv[1]).resolve(), argv[2:]
    script = mp_dqn / SCRIPT
    if not script.is_file():
        sys.exit(f"--mp-dqn {argv[1]}: no {SCRIPT} there; give a checkout of cycraig/MP-DQN")
    try:
        values = check_options(options)
    except ValueError as e:
        sys.exit(str(e))
    sys.path[:0] = [str(mp_dqn), str(ROOT)]
    write_stamp(values, options)
    import common.platform_domain
    import common.wrappers
    import gym
    import gym.wrappers

    make = gym.make

    def make_ours(env_id: str, *args: Any, **kwargs: Any) -> Any:
        return OursPlatform() if env_id == "Platform-v0" else make(env_id, *args, **kwargs)

    gym.make = make_ours
    gym.wrappers.Monitor = goal._monitor
    common.platform_domain.PlatformFlattenedActionWrapper = flattened
    common.wrappers.ScaledParameterisedActionWrapper = goal._identity
    common.wrappers.ScaledStateWrapper = goal._identity
    sys.argv = [str(script), *options]
    runpy.run_path(str(script), run_name="__main__")


if __name__ == "__main__":
    main()
