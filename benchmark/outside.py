"""Results of another codebase as runs of the store (``python -m benchmark import``).

Three sources (:data:`SOURCES`): the committed results of the public HER + P-DQN code
(:data:`HER_MPDQN`, below), and MP-DQN's own code on Goal, run here at its script's defaults,
on gym-goal (:data:`MP_DQN`) and on our port (:data:`MP_DQN_ON_OURS`): their output files and
the venv that ran them, read by :func:`ran_here_rows`.

The first importer reads the committed results of the public HER + P-DQN code,
`No-human-is-limited/HER-MPDQN <https://github.com/No-human-is-limited/HER-MPDQN>`_ at
:data:`HER_MPDQN`'s commit: ``results/<task>_task/<algo>/<seed>/<algo><kind>.npy`` with, per
seed, ``total_re`` (the training return of every episode; simple task only), ``avg_acc`` (the
training success over the last 10 episodes every 10 episodes on the simple task, over the last
100 every 100 on the complex one) and ``eval_success_rate`` / ``eval_return`` / ``eval_step``
(a 1000-episode greedy evaluation after training; absent for some runs). Neither the numbers
nor their meaning are changed.

Two steps, so that nothing needs the outside repository at test or reproduce time:

1. :func:`npy_rows` / :func:`write_csv`: its ``results/`` folder (a checkout, or the files
   extracted from its git objects) -> one long CSV ``task, algo, seed, kind, index, value``
   plus a JSON of the source (repository, commit, every file with its SHA-256), committed as
   ``data/outside/her_mpdqn.csv`` and ``.source.json``;
2. :func:`import_runs`: that CSV -> one run per (task, algorithm) of experiment
   :data:`EXPERIMENT` in a results store, on our port of the task, with the role of the
   algorithm (``peer.her_pdqn``, ...), so figures, tables and statistics read them like our
   runs: ``train.csv`` (the training return per episode where the source has it; success and
   length unknown: NaN), ``eval.csv`` (the final greedy evaluation, where the source has one),
   ``train_success.csv`` (the source's training-success curve: ``seed, episode, success,
   window``), ``config.json`` (``outside``: the source) and ``manifest.json``. A job's hash is
   the digest of its rows, so a changed CSV is a new job.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import subprocess
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.jobs import CONFIG_FORMAT, canonical_json, slug
from benchmark.store import atomic_write, git_commit, package_versions, sha256

REPOSITORY = Path(__file__).resolve().parents[1]
STAMP_SUFFIX = ".launcher.json"
"""What a launcher's stamp of one seed adds to ``<title><seed>`` beside the run script's files
(tools/outside/mpdqn_goal_on_ours.py writes it)."""
EXPERIMENT = "peer_results"
"""The experiment the imported runs belong to (no experiment file: they are not trained)."""
KINDS = ("total_re", "avg_acc", "eval_success_rate", "eval_return", "eval_step")
"""The result files read (the source also has ``acc`` and ``avg_step``, which no table uses)."""
CSV_COLUMNS = ("task", "algo", "seed", "kind", "index", "value")


GOAL_RETURN = 50.0
"""The return of a Goal episode that ends in a goal: MP-DQN's run script counts a goal scored
as a return of exactly 50 (``returns == 50.``); no other episode reaches it."""
PLATFORM_END_RETURN = 1.0 - 1e-9
"""A Platform episode that reaches the end of the level has a return of 1 (the per-step
rewards are the shares of the level covered, the last one up to its end), which their float
sum meets to within a few ulp; an episode that ends anywhere short of the end has less, by
the share it did not cover."""


@dataclass(frozen=True)
class Task:
    env: str
    """Our port of the task."""
    episodes: int
    """Training episodes of the committed runs."""
    window: int
    """Episodes ``avg_acc`` averages over, and logs every."""
    script: str = ""
    """The source's run script for the task (a source run here)."""
    env_repository: str = ""
    """Where the env the script ran on comes from (a source run here on its own env); empty
    when it ran on our port (through :attr:`launcher`)."""
    env_commit: str = ""
    success_return: float = math.nan
    """An episode succeeded when its return is at least this (a source run here): Goal's 50
    (:data:`GOAL_RETURN`), Platform's end of the level (:data:`PLATFORM_END_RETURN`)."""

    launcher: tuple[str, ...] = ()
    """Our script, relative to the repository, that ran the run script on our env in place of
    its own, then the files it builds on; the SHA-256 of their bytes in this order identifies
    it (:func:`launcher_sha256`). Empty: the run script ran as written, on its own env."""

    def succeeded(self, returns: np.ndarray) -> np.ndarray:
        """bool, per episode: its return reached :attr:`success_return`."""
        return returns >= self.success_return


@dataclass(frozen=True)
class Algo:
    name: str
    role: str
    flags: str = ""
    """The run script's options that select it (a source run here)."""


@dataclass(frozen=True)
class OutsideSource:
    key: str
    repository: str
    commit: str
    tasks: dict[str, Task]
    algos: dict[str, Algo]
    experiment: str = EXPERIMENT
    """The experiment its runs become."""
    layout: str = "committed"
    """``"committed"``: results committed to the repository (``<task>_task/<algo>/<seed>/``);
    ``"ran_here"``: its run scripts' output, from a run of its code here (:data:`MP_DQN`)."""
    on: str = ""
    """What its label adds after the commit, e.g. ``"our env"``."""

    @property
    def by_launcher(self) -> bool:
        """Whether its runs went through our launchers (:attr:`Task.launcher`), on our env."""
        return any(task.launcher for task in self.tasks.values())

    def folder(self, task: str, algo: str) -> str:
        """Where the source keeps one algorithm's results on one task, relative to its
        results folder."""
        return f"{task}_task/{algo}" if self.layout == "committed" else f"{task}/{algo}"

    def label(self, algo: str) -> str:
        """``"HER-PDQN [HER-MPDQN f479597]"``: the algorithm, marked as the outside code's."""
        where = f", {self.on}" if self.on else ""
        return f"{self.algos[algo].name} [{self.repository.split('/')[1]} {self.commit[:7]}{where}]"

    def command(self, task: str, algo: str) -> str:
        """The command that ran one algorithm's seeds (SEED, RESULTS and MP_DQN, a checkout
        of the source, stand for their values)."""
        spec = self.tasks[task]
        script = f"{spec.launcher[0]} --mp-dqn MP_DQN" if spec.launcher else spec.script
        return (
            f"OMP_NUM_THREADS=1 python {script} --seed SEED {self.algos[algo].flags} "
            f"--visualise False --title {algo} --save-dir RESULTS/{task}"
        )


HER_MPDQN = OutsideSource(
    key="her-mpdqn",
    repository="No-human-is-limited/HER-MPDQN",
    commit="f47959705984392e75d218cc565f82d5cacb5119",
    tasks={
        "simple": Task("PAMDP/PeerMoving-v0", 2000, 10),
        "complex": Task("PAMDP/PeerCatching-v0", 30_000, 100),
    },
    algos={
        "MP_DQN": Algo("MP-DQN", "peer.mpdqn"),
        "MP_DQN_HER": Algo("HER-MP-DQN", "peer.her_mpdqn"),
        "PA_DQN_HER": Algo("HER-PDQN", "peer.her_pdqn"),
    },
)
MP_DQN = OutsideSource(
    key="mp-dqn",
    repository="cycraig/MP-DQN",
    commit="eec13eb9b4e2c0099649e0639f2a8b93d7d0d5be",
    tasks={
        "goal": Task(
            "PAMDP/Goal-v0",
            20_000,
            100,
            script="run_goal_pdqn.py",
            env_repository="cycraig/gym-goal",
            env_commit="8e142bed61324c38d14295ed0e00f2de3fea9881",
            success_return=GOAL_RETURN,
        ),
        "platform": Task(
            "PAMDP/Platform-v0",
            20_000,
            100,
            script="run_platform_pdqn.py",
            env_repository="cycraig/gym-platform",
            env_commit="e9329879dbb62badbbef89648162c97ba1e4d837",
            success_return=PLATFORM_END_RETURN,
        ),
    },
    algos={
        "MPDQN": Algo("MP-DQN", "reference.mpdqn", "--multipass True"),
        "PDQN": Algo("P-DQN", "reference.pdqn", "--multipass False"),
    },
    experiment="standard_mpdqn_code",
    layout="ran_here",
)
"""MP-DQN's own code on Goal and Platform at its run scripts' defaults (20,000 training
episodes, then 1000 greedy evaluation episodes), run here in a venv of its own stack
(docs/envs.md, "MP-DQN's own code on Goal"): ``run_goal_pdqn.py --seed S --visualise False
--title T --save-dir <root>/goal`` plus the algorithm's flags writes ``<root>/goal/T/T<S>.npy``
(the return of every training episode) and ``T<S>e.npy`` (the return of every evaluation
episode); ``run_platform_pdqn.py`` likewise under ``<root>/platform``. One CSV per task
(``data/outside/mpdqn_goal.csv``, ...)."""
GOAL_LAUNCHER = "tools/outside/mpdqn_goal_on_ours.py"
MP_DQN_ON_OURS = replace(
    MP_DQN,
    key="mp-dqn-on-ours",
    algos={k: replace(a, role=f"{a.role}_on_ours") for k, a in MP_DQN.algos.items()},
    tasks={
        "goal": replace(
            MP_DQN.tasks["goal"], env_repository="", env_commit="", launcher=(GOAL_LAUNCHER,)
        ),
        "platform": replace(
            MP_DQN.tasks["platform"],
            env_repository="",
            env_commit="",
            launcher=("tools/outside/mpdqn_platform_on_ours.py", GOAL_LAUNCHER),
        ),
    },
    experiment="standard_mpdqn_code_on_ours",
    on="our env",
)
"""MP-DQN's own code on our ``PAMDP/Goal-v0`` and ``PAMDP/Platform-v0``: the same scripts,
options and output as :data:`MP_DQN`, run through each task's :attr:`Task.launcher`, which
hands the script our env in place of gym-goal's or gym-platform's and their wrappers
(docs/envs.md, "MP-DQN's own code on our Goal", "... on our Platform"). Beside :data:`MP_DQN`
it changes the env
alone."""
SOURCES = {s.key: s for s in (HER_MPDQN, MP_DQN, MP_DQN_ON_OURS)}


def _num(x: float) -> str:
    return "nan" if math.isnan(x) else repr(float(x))


# ------------------------------------------------------------------------ npy -> CSV
def _file(results_dir: Path, path: Path, array: np.ndarray) -> dict[str, Any]:
    return {
        "path": path.relative_to(results_dir).as_posix(),
        "sha256": sha256(path.read_bytes()),
        "shape": list(array.shape),
    }


def _stamp(path: Path, source: OutsideSource, task: str) -> dict[str, Any] | None:
    """The launcher's stamp of one seed's run (None for a source run as written), or
    ValueError when the stamp says the files came another way than ``source`` says."""
    others = sorted(k for k, v in SOURCES.items() if v.layout == "ran_here" and v is not source)
    launcher = source.tasks[task].launcher
    if not launcher:
        if path.is_file():
            raise ValueError(
                f"{path}: this seed ran through our launcher, on our env; convert it as "
                f"{' or '.join(others)}"
            )
        return None
    if not path.is_file():
        raise ValueError(
            f"{path} is missing: {source.key} converts only runs of {launcher[0]}, which "
            f"stamps each seed; runs of the script as written convert as {' or '.join(others)}"
        )
    return dict(json.loads(path.read_text()))


def ran_here_rows(
    results_dir: Path, source: OutsideSource = MP_DQN
) -> tuple[list[list[str]], list[dict[str, Any]], list[dict[str, Any]]]:
    """The rows of a source's run-script output under ``results_dir``
    (``<task>/<algo>/<algo><seed>.npy`` and ``...e.npy``) and every file read. Per seed:
    ``avg_acc``, the share of successes (:meth:`Task.succeeded`: a goal on Goal, the end of the
    level on Platform) in each window of training episodes (:attr:`Task.window`);
    ``eval_success_rate`` and ``eval_return``, the share of successes and the mean return of the
    evaluation episodes; ``eval_episode_return``, each evaluation episode's return as the file
    holds it. A seed must have trained the task's episodes. Last, the launcher's stamp of each
    seed (a task with a :attr:`Task.launcher`; one is required per seed, and refused
    for a source run as written)."""
    if not _counts_success(source):
        raise ValueError(f"{source.key}: a task without success_return cannot count successes")
    rows: list[list[str]] = []
    files: list[dict[str, Any]] = []
    stamps: list[dict[str, Any]] = []
    for task, spec in source.tasks.items():
        for algo in source.algos:
            folder = results_dir / source.folder(task, algo)
            found = {}
            for path in folder.glob(f"{algo}*e.npy"):
                seed_text = path.name[len(algo) : -len("e.npy")]
                if seed_text.isdigit():
                    found[int(seed_text)] = path
            for seed, eval_path in sorted(found.items()):
                train_path = folder / f"{algo}{seed}.npy"
                if not train_path.is_file():
                    raise ValueError(f"{eval_path} has no training returns {train_path.name}")
                train = np.load(train_path, allow_pickle=False).astype(np.float64)
                returns = np.load(eval_path, allow_pickle=False).astype(np.float64)
                if train.shape != (spec.episodes,) or returns.ndim != 1 or returns.size == 0:
                    raise ValueError(
                        f"{train_path.parent}: seed {seed} has {train.shape} training and "
                        f"{returns.shape} evaluation returns; expected ({spec.episodes},) "
                        "training returns (the run script's default) and a non-empty evaluation"
                    )
                files += [
                    _file(results_dir, train_path, train),
                    _file(results_dir, eval_path, returns),
                ]
                stamp = _stamp(folder / f"{algo}{seed}{STAMP_SUFFIX}", source, task)
                stamps += [] if stamp is None else [stamp]
                wins = spec.succeeded(train).reshape(-1, spec.window).mean(axis=1)
                kinds = {
                    "avg_acc": wins,
                    "eval_success_rate": [spec.succeeded(returns).mean()],
                    "eval_return": [returns.mean()],
                    "eval_episode_return": returns,
                }
                rows += [
                    [task, algo, str(seed), kind, str(i), _num(v)]
                    for kind, values in kinds.items()
                    for i, v in enumerate(values)
                ]
    return rows, files, stamps


def _counts_success(source: OutsideSource) -> bool:
    """Has every task of a source run here what counts as a success?"""
    return all(not math.isnan(t.success_return) for t in source.tasks.values())


def launcher_sha256(files: tuple[str, ...]) -> str:
    """SHA-256 of a launcher's code (:attr:`Task.launcher`): its files' bytes in that order
    (for a launcher of one file, that file's SHA-256)."""
    return sha256(b"".join((REPOSITORY / name).read_bytes() for name in files))


def launcher_description(spec: Task, stamps: list[dict[str, Any]]) -> dict[str, Any]:
    """The launcher and env code every seed's stamp names, or ValueError when the seeds ran
    through different ones or through another launcher than this checkout's."""
    ran = sorted({(s.get("sha256", ""), s.get("training_code_digest", "")) for s in stamps})
    current = launcher_sha256(spec.launcher)
    if len(ran) != 1:
        raise ValueError(
            f"the seeds' stamps name {len(ran)} launcher and env-code versions ({ran}); "
            "convert runs of one version together"
        )
    ((launcher, digest),) = ran
    if launcher != current:
        raise ValueError(
            f"the runs' stamps name {spec.launcher[0]} with SHA-256 {launcher[:12]}..., this "
            f"checkout's has {current[:12]}...: convert them at the commit whose launcher ran "
            "them"
        )
    built_on = {"built_on": list(spec.launcher[1:])} if spec.launcher[1:] else {}
    return {
        "launcher": {"path": spec.launcher[0], **built_on, "sha256": launcher},
        "env_code": {"training_code_digest": digest},
    }


def venv_description(venv: Path) -> dict[str, Any]:
    """The Python version and installed packages of the venv that ran a source's code."""
    python = venv / "bin" / "python"
    if not python.is_file():
        raise ValueError(f"--venv {venv}: no bin/python there; give the venv that ran the code")
    script = (
        "import json, platform, importlib.metadata as m; print(json.dumps({'python': "
        "platform.python_version(), 'packages': {d.metadata['Name']: d.version for d in "
        "m.distributions()}}))"
    )
    done = subprocess.run([str(python), "-c", script], capture_output=True, text=True, check=True)
    found = json.loads(done.stdout)
    found["packages"] = dict(sorted(found["packages"].items(), key=lambda kv: kv[0].lower()))
    return found


def npy_rows(
    results_dir: Path, source: OutsideSource = HER_MPDQN, venv: Path | None = None
) -> tuple[list[list[str]], dict]:
    """The rows of every result file under ``results_dir`` and the source description (every
    file read, with its SHA-256 and shape; for a source run here, also the commands and the
    venv, ``venv``, that ran it)."""
    if source.layout == "ran_here":
        if venv is None:
            raise ValueError(
                f"{source.repository} ran here: give --venv, the venv that ran it (its "
                "versions are part of the source)"
            )
        rows, files, stamps = ran_here_rows(results_dir, source)
        if not files:
            raise ValueError(
                f"{results_dir} holds no {source.repository} result files "
                "(<task>/<algo>/<algo><seed>e.npy)"
            )
        ran = {(row[0], row[1]) for row in rows}  # (task, algo) of every seed read
        tasks = sorted({task for task, _ in ran})
        if len(tasks) > 1:
            raise ValueError(
                f"{results_dir} holds results of {' and '.join(tasks)}: convert one task per "
                "CSV (the source names the env its task ran on)"
            )
        spec = source.tasks[tasks[0]]
        doc = {
            "repository": source.repository,
            "commit": source.commit,
            **(
                {"env_repository": spec.env_repository, "env_commit": spec.env_commit}
                if spec.env_repository
                else {"envs": {tasks[0]: f"{spec.env} (this repository)"}}
            ),
            "commands": {
                algo: source.command(task, algo)
                for task in tasks
                for algo in source.algos
                if (task, algo) in ran
            },
            "venv": venv_description(venv),
            "files": files,
        }
        if spec.launcher:
            doc.update(launcher_description(spec, stamps))
        return rows, doc
    if venv is not None:
        ran_here = sorted(k for k, v in SOURCES.items() if v.layout == "ran_here")
        raise ValueError(
            f"--venv is for a source run here ({', '.join(ran_here)}); {source.key}'s results "
            "were committed by its authors"
        )
    rows: list[list[str]] = []
    files: list[dict[str, Any]] = []
    for task in source.tasks:
        for algo in source.algos:
            for seed_dir in sorted((results_dir / f"{task}_task" / algo).glob("*"), key=_seed):
                if not seed_dir.name.isdigit():
                    continue
                for kind in KINDS:
                    path = seed_dir / f"{algo}{kind}.npy"
                    if not path.is_file():
                        continue
                    values = np.atleast_1d(np.load(path, allow_pickle=False)).astype(np.float64)
                    files.append(
                        {
                            "path": f"results/{task}_task/{algo}/{seed_dir.name}/{path.name}",
                            "sha256": sha256(path.read_bytes()),
                            "shape": list(np.load(path, allow_pickle=False).shape),
                        }
                    )
                    rows += [
                        [task, algo, seed_dir.name, kind, str(i), _num(v)]
                        for i, v in enumerate(values.ravel())
                    ]
    if not files:
        raise ValueError(
            f"{results_dir} holds no {source.repository} result files "
            "(<task>_task/<algo>/<seed>/<algo><kind>.npy)"
        )
    doc = {"repository": source.repository, "commit": source.commit, "files": files}
    return rows, doc


def _seed(path: Path) -> tuple[int, str]:
    return (int(path.name), "") if path.name.isdigit() else (1 << 30, path.name)


def write_csv(
    results_dir: Path, out: Path, source: OutsideSource = HER_MPDQN, venv: Path | None = None
) -> Path:
    """``out`` (the long CSV) and ``out`` with ``.source.json`` beside it."""
    rows, doc = npy_rows(results_dir, source, venv)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    writer.writerows(rows)
    atomic_write(out, text.getvalue().encode())
    atomic_write(out.with_suffix(".source.json"), (json.dumps(doc, indent=1) + "\n").encode())
    return out


# ------------------------------------------------------------------------ CSV -> runs
def read_csv(path: Path) -> dict[tuple[str, str], dict[int, dict[str, np.ndarray]]]:
    """(task, algo) -> seed -> kind -> values in index order, from the long CSV."""
    found: dict[tuple[str, str], dict[int, dict[str, dict[int, float]]]] = {}
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        if tuple(reader.fieldnames or ()) != CSV_COLUMNS:
            raise ValueError(
                f"{path}: expected columns {list(CSV_COLUMNS)}, got {reader.fieldnames}"
            )
        for r in reader:
            cell = found.setdefault((r["task"], r["algo"]), {}).setdefault(int(r["seed"]), {})
            cell.setdefault(r["kind"], {})[int(r["index"])] = float(r["value"])
    return {
        key: {
            seed: {k: np.array([v[i] for i in sorted(v)]) for k, v in kinds.items()}
            for seed, kinds in seeds.items()
        }
        for key, seeds in found.items()
    }


def _repo_path(path: Path) -> str:
    """``path`` relative to the repository when inside it (so the job's hash does not depend
    on where the repository lies), else its name."""
    try:
        return path.resolve().relative_to(REPOSITORY).as_posix()
    except ValueError:
        return path.name


def _csv(columns: Iterable[str], rows: Iterable[Iterable[Any]]) -> bytes:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(list(columns))
    for row in rows:
        writer.writerow([_num(x) if isinstance(x, float) else x for x in row])
    return out.getvalue().encode()


def run_files(
    source: OutsideSource, task: str, algo: str, seeds: dict[int, dict[str, np.ndarray]]
) -> dict[str, bytes]:
    """train.csv, eval.csv and train_success.csv of one imported run."""
    spec = source.tasks[task]
    order = sorted(seeds)
    train = []
    evals = []
    curve = []
    for member, seed in enumerate(order):
        kinds = seeds[seed]
        for episode, ret in enumerate(kinds.get("total_re", [])):
            train.append([member, seed, episode, float(ret), math.nan, math.nan])
        if "eval_success_rate" in kinds and len(kinds["eval_success_rate"]):
            success = float(kinds["eval_success_rate"][0])
            ret = float(kinds["eval_return"][0]) if len(kinds.get("eval_return", [])) else math.nan
            steps = float(kinds["eval_step"][0]) if len(kinds.get("eval_step", [])) else math.nan
            evals.append([member, seed, spec.episodes, success, ret, steps, 0])
        for i, success in enumerate(kinds.get("avg_acc", [])):
            curve.append([seed, (i + 1) * spec.window, float(success), spec.window])
    return {
        "train.csv": _csv(("member", "seed", "episode", "return", "success", "length"), train),
        "eval.csv": _csv(
            ("member", "seed", "episode", "success_rate", "mean_return", "mean_steps", "diverged"),
            evals,
        ),
        "train_success.csv": _csv(("seed", "episode", "success", "window"), curve),
    }


def check_described(described: dict[str, Any], source: OutsideSource, csv_path: Path) -> None:
    """ValueError when a CSV's ``.source.json`` says its runs came another way than ``source``
    says (another repository, or through our launcher or not), so that no data is imported
    under another source's experiment and label."""
    if not described:
        return
    by_launcher = "launcher" in described
    if described.get("repository") != source.repository or by_launcher != source.by_launcher:
        how = "through our launcher, on our env" if by_launcher else "as its script ran them"
        fits = [
            k
            for k, v in SOURCES.items()
            if v.repository == described.get("repository") and v.by_launcher == by_launcher
        ]
        raise ValueError(
            f"{csv_path}: its source is {described.get('repository')}, run {how}; import it "
            f"as {' or '.join(fits) or 'its own source'}, not {source.key}"
        )


def import_runs(csv_path: Path, results: Path, source: OutsideSource = HER_MPDQN) -> list[Path]:
    """Write every (task, algorithm) of the long CSV as a finished job of the source's
    experiment (:data:`EXPERIMENT` for :data:`HER_MPDQN`) under ``results``; returns the job
    folders."""
    data = read_csv(csv_path)
    doc_path = csv_path.with_suffix(".source.json")
    described = json.loads(doc_path.read_text()) if doc_path.is_file() else {}
    check_described(described, source, csv_path)
    for task, algo in sorted(data):  # every check before anything is written
        if task not in source.tasks or algo not in source.algos:
            raise ValueError(
                f"{csv_path}: unknown task {task!r} or algorithm {algo!r}; known: "
                f"{sorted(source.tasks)}, {sorted(source.algos)}"
            )
    tasks = sorted({task for task, _ in data})
    if source.layout == "ran_here" and len(tasks) > 1:
        raise ValueError(
            f"{csv_path}: holds the tasks {tasks}; a CSV of {source.key} holds one task, so "
            "that its .source.json names the one env it ran on (write one CSV per task)"
        )
    written = []
    prefix = "results/" if source.layout == "committed" else ""
    for (task, algo), seeds in sorted(data.items()):
        spec, label = source.tasks[task], source.label(algo)
        files = run_files(source, task, algo, seeds)
        paths = [
            f["path"]
            for f in described.get("files", [])
            if f["path"].startswith(prefix + source.folder(task, algo) + "/")
        ]
        config = {
            "format": CONFIG_FORMAT,
            "experiment": source.experiment,
            "label": label,
            "env": spec.env,
            "env_options": {},
            "algo": f"outside:{source.key}/{algo}",
            "algo_config": {},
            "loop": {"episodes": spec.episodes},
            "seeds": sorted(seeds),
            "outside": {
                "repository": source.repository,
                "commit": source.commit,
                "algorithm": algo,
                "task": task,
                "data": _repo_path(csv_path),
                "files": paths,
            },
        }
        if spec.env_repository:
            config["outside"]["env_repository"] = spec.env_repository
            config["outside"]["env_commit"] = spec.env_commit
        if spec.launcher:
            config["outside"]["launcher"] = spec.launcher[0]
        digest = hashlib.sha256(
            canonical_json(config).encode() + b"".join(files[k] for k in sorted(files))
        ).hexdigest()[:16]
        run_folder = results / "runs" / source.experiment / slug(spec.env) / slug(label)
        folder = run_folder / digest
        for name, data_bytes in files.items():
            atomic_write(folder / name, data_bytes)
        atomic_write(folder / "config.json", (json.dumps(config, indent=2) + "\n").encode())
        manifest = {
            "job": digest,
            "experiment": source.experiment,
            "label": label,
            "env": spec.env,
            "seeds": sorted(seeds),
            "diverged": [False] * len(seeds),
            "imported_from": config["outside"],
            "packages": package_versions(),
            "git": git_commit(),
            "files": {
                name: sha256((folder / name).read_bytes())
                for name in ("config.json", "train.csv", "eval.csv", "train_success.csv")
            },
        }
        atomic_write(folder / "manifest.json", (json.dumps(manifest, indent=2) + "\n").encode())
        atomic_write(
            run_folder / "roles.json",
            (json.dumps({"roles": [source.algos[algo].role]}) + "\n").encode(),
        )
        atomic_write(folder / "DONE", b"")
        written.append(folder)
    return written
