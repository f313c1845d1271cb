"""Outside results as runs (benchmark/outside.py): the public HER-MPDQN code's npy layout
converts to the committed long CSV and back into runs of the store, with their source, read
by paper_figures like ours; the committed data still says what its files said."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from benchmark import outside
from paper_figures.data.load import load_results

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "data" / "outside" / "her_mpdqn.csv"
MPDQN_DATA = ROOT / "data" / "outside" / "mpdqn_goal.csv"
ON_OURS_DATA = ROOT / "data" / "outside" / "mpdqn_goal_on_ours.csv"
PLATFORM_DATA = ROOT / "data" / "outside" / "mpdqn_platform.csv"
PLATFORM_ON_OURS_DATA = ROOT / "data" / "outside" / "mpdqn_platform_on_ours.csv"


def fake_results(root: Path) -> Path:
    """A tiny results/ folder in the public code's layout: two seeds of HER-PDQN on the
    simple task (a final evaluation), one of MP-DQN on the complex task (none)."""
    for seed, success in ((0, 0.5), (1, 0.7)):
        folder = root / "simple_task" / "PA_DQN_HER" / str(seed)
        folder.mkdir(parents=True)
        np.save(folder / "PA_DQN_HERtotal_re.npy", np.array([-200.0, -150.0, -10.0, -5.0]))
        np.save(folder / "PA_DQN_HERavg_acc.npy", np.array([0.1 * (seed + 1), 0.4]))
        np.save(folder / "PA_DQN_HEReval_success_rate.npy", np.array(success))
        np.save(folder / "PA_DQN_HEReval_return.npy", np.array(-40.0))
        np.save(folder / "PA_DQN_HEReval_step.npy", np.array(41.0))
    folder = root / "complex_task" / "MP_DQN" / "20"
    folder.mkdir(parents=True)
    np.save(folder / "MP_DQNavg_acc.npy", np.zeros(3))
    np.save(folder / "MP_DQNeval_success_rate.npy", np.zeros(0))
    return root


def test_npy_to_csv_to_runs(tmp_path: Path) -> None:
    csv_path = outside.write_csv(fake_results(tmp_path / "results"), tmp_path / "her.csv")
    source = json.loads(csv_path.with_suffix(".source.json").read_text())
    assert source["commit"] == outside.HER_MPDQN.commit and len(source["files"]) == 12
    lines = csv_path.read_text().splitlines()
    assert lines[0] == "task,algo,seed,kind,index,value"
    assert "simple,PA_DQN_HER,1,eval_success_rate,0,0.7" in lines
    folders = outside.import_runs(csv_path, tmp_path / "store")
    assert len(folders) == 2
    results = load_results(tmp_path / "store")
    runs = results.runs.set_index("label")
    her = runs.loc["HER-PDQN [HER-MPDQN f479597]"]
    assert her["env"] == "PAMDP/PeerMoving-v0" and her["roles"] == "peer.her_pdqn"
    assert her["experiment"] == outside.EXPERIMENT
    seeds = results.seeds.set_index("label").loc["HER-PDQN [HER-MPDQN f479597]"]
    assert sorted(seeds["final_success"]) == [0.5, 0.7]
    assert (seeds["final_episode"] == 2000).all()
    assert list(results.train[results.train["seed"] == 0]["return"]) == [-200, -150, -10, -5]
    run = tmp_path / "store" / "runs" / outside.EXPERIMENT / "PeerMoving-v0"
    (curve,) = (run / "HER-PDQN_HER-MPDQN_f479597").glob("*/train_success.csv")
    assert curve.read_text().splitlines()[1:3] == ["0,10,0.1,10", "0,20,0.4,10"]
    config = json.loads((folders[1] / "config.json").read_text())
    assert config["outside"]["repository"] == "No-human-is-limited/HER-MPDQN"
    # importing again writes the same jobs; a changed value is a new job
    assert outside.import_runs(csv_path, tmp_path / "store") == folders
    csv_path.write_text(
        csv_path.read_text().replace("eval_success_rate,0,0.7", "eval_success_rate,0,0.8")
    )
    assert outside.import_runs(csv_path, tmp_path / "store") != folders


def test_a_folder_without_results_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="holds no No-human-is-limited/HER-MPDQN result files"):
        outside.write_csv(tmp_path, tmp_path / "x.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("task,algo,seed,kind,index,value\nsimple,PA_DQN,0,avg_acc,0,0.1\n")
    with pytest.raises(ValueError, match="unknown task 'simple' or algorithm 'PA_DQN'"):
        outside.import_runs(bad, tmp_path / "store")


def test_the_committed_data_says_what_the_public_code_committed(tmp_path: Path) -> None:
    """The numbers quoted for the public code (its seeds, final greedy success per task and
    algorithm) come back out of the committed CSV."""
    done = subprocess.run(
        [sys.executable, "-m", "benchmark", "import", "her-mpdqn", str(DATA), "--results",
         str(tmp_path)], capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    seeds = load_results(tmp_path).seeds
    final = seeds.groupby(["env", "label"])["final_success"]
    means = final.mean().round(3).to_dict()
    counts = final.size().to_dict()
    moving, catching = "PAMDP/PeerMoving-v0", "PAMDP/PeerCatching-v0"
    assert means[(moving, "MP-DQN [HER-MPDQN f479597]")] == 0.412
    assert means[(moving, "HER-MP-DQN [HER-MPDQN f479597]")] == 0.81
    assert means[(moving, "HER-PDQN [HER-MPDQN f479597]")] == 0.725
    assert means[(catching, "HER-MP-DQN [HER-MPDQN f479597]")] == 0.859
    assert counts[(moving, "HER-PDQN [HER-MPDQN f479597]")] == 7
    assert counts[(catching, "HER-MP-DQN [HER-MPDQN f479597]")] == 3  # seeds 0, 1, 100 only
    source = json.loads(DATA.with_suffix(".source.json").read_text())
    assert source["commit"] == "f47959705984392e75d218cc565f82d5cacb5119"


# ------------------------------------------------------------------ MP-DQN's code, run here
def fake_run_here(root: Path, evals: dict[int, np.ndarray], episodes: int = 20_000) -> Path:
    """MP-DQN's run-script output for MP-DQN on Goal: per seed, the training returns (a goal
    in the second half of every window of 100) and the given evaluation returns."""
    folder = root / "goal" / "MPDQN"
    folder.mkdir(parents=True)
    train = np.full(episodes, -7.5)
    train[np.arange(episodes) % 100 >= 50] = outside.GOAL_RETURN
    for seed, returns in evals.items():
        np.save(folder / f"MPDQN{seed}.npy", train)
        np.save(folder / f"MPDQN{seed}e.npy", returns)
    return root


def venv_prefix() -> Path:
    return Path(sys.prefix)


def test_a_run_here_converts_with_its_commands_and_venv(tmp_path: Path) -> None:
    evals = {0: np.array([50.0, -3.25, 50.0, 50.0]), 3: np.array([-1.0, -2.0])}
    csv_path = outside.write_csv(
        fake_run_here(tmp_path / "ref", evals), tmp_path / "m.csv", outside.MP_DQN, venv_prefix()
    )
    doc = json.loads(csv_path.with_suffix(".source.json").read_text())
    assert (doc["repository"], doc["env_repository"]) == ("cycraig/MP-DQN", "cycraig/gym-goal")
    assert "--multipass True" in doc["commands"]["MPDQN"]
    assert doc["venv"]["packages"]["numpy"] == np.__version__
    assert [f["path"] for f in doc["files"]] == [
        "goal/MPDQN/MPDQN0.npy", "goal/MPDQN/MPDQN0e.npy",
        "goal/MPDQN/MPDQN3.npy", "goal/MPDQN/MPDQN3e.npy",
    ]  # fmt: skip
    lines = csv_path.read_text().splitlines()
    assert "goal,MPDQN,0,eval_success_rate,0,0.75" in lines
    assert "goal,MPDQN,0,eval_return,0,36.6875" in lines
    assert "goal,MPDQN,3,eval_episode_return,1,-2.0" in lines
    assert "goal,MPDQN,0,avg_acc,199,0.5" in lines and "goal,MPDQN,0,avg_acc,200,0.5" not in lines
    (folder,) = outside.import_runs(csv_path, tmp_path / "store", outside.MP_DQN)
    results = load_results(tmp_path / "store")
    (run,) = results.runs.itertuples()
    assert (run.experiment, run.env, run.roles) == (
        "standard_mpdqn_code", "PAMDP/Goal-v0", "reference.mpdqn"
    )  # fmt: skip
    assert run.label == "MP-DQN [MP-DQN eec13eb]"
    seeds = results.seeds.sort_values("seed")
    assert list(seeds["final_success"]) == [0.75, 0.0]
    assert (seeds["final_episode"] == 20_000).all()
    config = json.loads((folder / "config.json").read_text())
    assert config["outside"]["files"] == [f["path"] for f in doc["files"]]
    assert config["outside"]["env_commit"] == outside.MP_DQN.tasks["goal"].env_commit


LAUNCHER = ROOT / "tools" / "outside" / "mpdqn_goal_on_ours.py"


def stamp_runs(ref: Path, sha: str | None = None, digest: str = "0123456789abcdef") -> Path:
    """A launcher stamp beside every seed of MP-DQN under ``ref`` (as the launcher writes
    them; ``sha`` defaults to the committed launcher's)."""
    sha = sha or hashlib.sha256(LAUNCHER.read_bytes()).hexdigest()
    for path in (ref / "goal" / "MPDQN").glob("MPDQN*e.npy"):
        name = path.name.removesuffix("e.npy") + outside.STAMP_SUFFIX
        stamp = {"launcher": "tools/outside/mpdqn_goal_on_ours.py", "sha256": sha}
        (path.parent / name).write_text(json.dumps({**stamp, "training_code_digest": digest}))
    return ref


def test_a_run_on_our_env_names_our_launcher_and_env_and_is_its_own_experiment(
    tmp_path: Path,
) -> None:
    """The same output files, run through tools/outside/mpdqn_goal_on_ours.py: the source says
    that launcher (the SHA-256 and env-code digest its stamps name) ran the script on our env,
    names no gym-goal commit, and the runs are their own experiment, role and label."""
    ref = stamp_runs(fake_run_here(tmp_path / "ref", {0: np.array([50.0, -3.0])}))
    source = outside.MP_DQN_ON_OURS
    csv_path = outside.write_csv(ref, tmp_path / "o.csv", source, venv_prefix())
    doc = json.loads(csv_path.with_suffix(".source.json").read_text())
    assert doc["launcher"] == {
        "path": "tools/outside/mpdqn_goal_on_ours.py",
        "sha256": hashlib.sha256(LAUNCHER.read_bytes()).hexdigest(),
    }
    assert "env_repository" not in doc and doc["envs"] == {
        "goal": "PAMDP/Goal-v0 (this repository)"
    }
    assert doc["env_code"] == {"training_code_digest": "0123456789abcdef"}
    # a command for each algorithm that has files, no more
    assert list(doc["commands"]) == ["MPDQN"] and doc["commands"]["MPDQN"].startswith(
        "OMP_NUM_THREADS=1 python tools/outside/mpdqn_goal_on_ours.py --mp-dqn MP_DQN --seed SEED "
        "--multipass True --visualise False"
    )
    (folder,) = outside.import_runs(csv_path, tmp_path / "store", source)
    (run,) = load_results(tmp_path / "store").runs.itertuples()
    assert (run.experiment, run.roles, run.label) == (
        "standard_mpdqn_code_on_ours", "reference.mpdqn_on_ours", "MP-DQN [MP-DQN eec13eb, our env]"
    )  # fmt: skip
    outside_config = json.loads((folder / "config.json").read_text())["outside"]
    assert outside_config["launcher"] == "tools/outside/mpdqn_goal_on_ours.py"
    assert "env_commit" not in outside_config


def test_a_platform_run_on_our_env_names_both_files_of_its_launcher(tmp_path: Path) -> None:
    """Platform's launcher builds on the Goal one: its stamps carry the SHA-256 of both files,
    the source names it and what it builds on, and the runs are on our Platform port; a stamp
    of the Platform file alone (a launcher of another code) is refused."""
    folder = tmp_path / "ref" / "platform" / "MPDQN"
    folder.mkdir(parents=True)
    np.save(folder / "MPDQN0.npy", np.full(20_000, 0.5))
    np.save(folder / "MPDQN0e.npy", np.array([1.0, 0.5]))
    files = outside.MP_DQN_ON_OURS.tasks["platform"].launcher
    stamp_path = folder / f"MPDQN0{outside.STAMP_SUFFIX}"
    alone = hashlib.sha256((ROOT / files[0]).read_bytes()).hexdigest()
    stamp_path.write_text(json.dumps({"sha256": alone, "training_code_digest": "d"}))
    with pytest.raises(ValueError, match="convert them at the commit whose launcher ran them"):
        outside.write_csv(
            tmp_path / "ref", tmp_path / "p.csv", outside.MP_DQN_ON_OURS, venv_prefix()
        )
    sha = outside.launcher_sha256(files)
    stamp_path.write_text(json.dumps({"sha256": sha, "training_code_digest": "d"}))
    csv_path = outside.write_csv(
        tmp_path / "ref", tmp_path / "p.csv", outside.MP_DQN_ON_OURS, venv_prefix()
    )
    doc = json.loads(csv_path.with_suffix(".source.json").read_text())
    assert doc["launcher"] == {
        "path": "tools/outside/mpdqn_platform_on_ours.py",
        "built_on": ["tools/outside/mpdqn_goal_on_ours.py"],
        "sha256": sha,
    }
    assert doc["envs"] == {"platform": "PAMDP/Platform-v0 (this repository)"}
    assert doc["commands"]["MPDQN"].startswith(
        "OMP_NUM_THREADS=1 python tools/outside/mpdqn_platform_on_ours.py --mp-dqn MP_DQN"
    )
    (job,) = outside.import_runs(csv_path, tmp_path / "store", outside.MP_DQN_ON_OURS)
    config = json.loads((job / "config.json").read_text())
    assert config["env"] == "PAMDP/Platform-v0"
    assert config["outside"]["launcher"] == "tools/outside/mpdqn_platform_on_ours.py"


def test_the_stamps_tell_how_the_files_were_made_and_a_mismatch_is_refused(
    tmp_path: Path,
) -> None:
    """Files without the launcher's stamps do not convert as "our env", stamped files do not
    convert as the script's own env, seeds of two launcher versions do not convert together,
    nor stamps of a launcher other than the checkout's; and a CSV imports only as the source
    its .source.json names. Each refusal writes nothing."""
    plain = fake_run_here(tmp_path / "plain", {0: np.array([50.0]), 1: np.array([-1.0])})
    on_ours = outside.MP_DQN_ON_OURS
    with pytest.raises(ValueError, match=r"MPDQN0\.launcher\.json is missing: mp-dqn-on-ours"):
        outside.write_csv(plain, tmp_path / "a.csv", on_ours, venv_prefix())
    stamped = stamp_runs(fake_run_here(tmp_path / "stamped", {0: np.array([50.0])}))
    with pytest.raises(ValueError, match="ran through our launcher, on our env; convert it as"):
        outside.write_csv(stamped, tmp_path / "a.csv", outside.MP_DQN, venv_prefix())
    other = stamp_runs(fake_run_here(tmp_path / "other", {0: np.array([50.0])}), sha="f" * 64)
    with pytest.raises(ValueError, match="convert them at the commit whose launcher ran them"):
        outside.write_csv(other, tmp_path / "a.csv", on_ours, venv_prefix())
    stamp_runs(plain)
    (plain / "goal" / "MPDQN" / "MPDQN1.launcher.json").write_text(
        json.dumps({"sha256": "e" * 64, "training_code_digest": "x"})
    )
    with pytest.raises(ValueError, match="name 2 launcher and env-code versions"):
        outside.write_csv(plain, tmp_path / "a.csv", on_ours, venv_prefix())
    assert not (tmp_path / "a.csv").exists()
    with pytest.raises(ValueError, match="import it as mp-dqn, not mp-dqn-on-ours"):
        outside.import_runs(MPDQN_DATA, tmp_path / "store", on_ours)
    with pytest.raises(ValueError, match="run through our launcher, on our env; import it as mp-d"):
        outside.import_runs(ON_OURS_DATA, tmp_path / "store", outside.MP_DQN)
    with pytest.raises(ValueError, match="not her-mpdqn"):
        outside.import_runs(MPDQN_DATA, tmp_path / "store")
    assert not (tmp_path / "store").exists()


def test_the_launcher_writes_the_stamp_the_importer_reads() -> None:
    from tools.outside import mpdqn_goal_on_ours

    assert mpdqn_goal_on_ours.STAMP_SUFFIX == outside.STAMP_SUFFIX
    options = ["--seed", "3", "--title", "MPDQN", "--save-dir", "R/goal", "--visualise", "False"]
    path = mpdqn_goal_on_ours.stamp_path(mpdqn_goal_on_ours.check_options(options))
    assert path == Path("R/goal/MPDQN/MPDQN3.launcher.json")


def test_a_platform_run_counts_the_end_of_the_level_and_names_gym_platform(tmp_path: Path) -> None:
    """Platform's success is a return of 1 (the whole level) up to the float sum's few ulp,
    tested at the threshold: 1 - 1e-9 counts, 1 - 2e-9 (short of the end) does not; the source
    names gym-platform and run_platform_pdqn.py, and the runs are on our Platform port."""
    folder = tmp_path / "ref" / "platform" / "MPDQN"
    folder.mkdir(parents=True)
    train = np.full(20_000, 0.25)
    train[::4] = 1.0
    np.save(folder / "MPDQN0.npy", train)
    evals = np.array([1.0, 1.0000000000000002, 0.9999999999999999, 1 - 1e-9, 1 - 2e-9, 0.5])
    np.save(folder / "MPDQN0e.npy", evals)
    csv_path = outside.write_csv(
        tmp_path / "ref", tmp_path / "p.csv", outside.MP_DQN, venv_prefix()
    )
    doc = json.loads(csv_path.with_suffix(".source.json").read_text())
    assert (doc["env_repository"], doc["env_commit"][:7]) == ("cycraig/gym-platform", "e932987")
    assert "python run_platform_pdqn.py --seed SEED --multipass True" in doc["commands"]["MPDQN"]
    lines = csv_path.read_text().splitlines()
    assert f"platform,MPDQN,0,eval_success_rate,0,{4 / 6!r}" in lines
    assert "platform,MPDQN,0,avg_acc,199,0.25" in lines
    (folder,) = outside.import_runs(csv_path, tmp_path / "store", outside.MP_DQN)
    results = load_results(tmp_path / "store")
    (run,) = results.runs.itertuples()
    assert (run.env, run.roles) == ("PAMDP/Platform-v0", "reference.mpdqn")
    (row,) = results.eval.itertuples()
    assert row.mean_return == pytest.approx(evals.mean(), rel=1e-12)
    # one task per CSV: the source names the env its task ran on
    fake_run_here(tmp_path / "ref", {0: np.array([50.0])})
    with pytest.raises(ValueError, match="holds results of goal and platform: convert one task"):
        outside.write_csv(tmp_path / "ref", tmp_path / "both.csv", outside.MP_DQN, venv_prefix())
    assert not (tmp_path / "both.csv").exists()


def test_a_hand_made_csv_of_two_tasks_or_an_unknown_one_imports_nothing(tmp_path: Path) -> None:
    """The converter writes one task per CSV; a CSV made otherwise is refused at import, as is
    one naming a task or algorithm the source does not have, before any run is written."""
    csv_path = outside.write_csv(
        fake_run_here(tmp_path / "ref", {0: np.array([50.0])}), tmp_path / "g.csv",
        outside.MP_DQN, venv_prefix(),
    )  # fmt: skip
    lines = csv_path.read_text().splitlines()
    body = [line for line in lines[1:] if line.startswith("goal,")]
    for bad, match in (
        ([line.replace("goal,", "platform,", 1) for line in body], "holds the tasks"),
        ([line.replace(",MPDQN,", ",SPDQN,", 1) for line in body], "unknown task"),
    ):
        both = tmp_path / f"{match.split()[0]}.csv"
        both.write_text("\n".join([*lines, *bad]) + "\n")
        with pytest.raises(ValueError, match=match):
            outside.import_runs(both, tmp_path / "store", outside.MP_DQN)
        assert not (tmp_path / "store").exists()


def test_a_run_here_that_stopped_short_or_lacks_its_venv_is_refused(tmp_path: Path) -> None:
    short = fake_run_here(tmp_path / "short", {0: np.array([50.0])}, episodes=19_900)
    with pytest.raises(ValueError, match=r"seed 0 has \(19900,\) training .* expected \(20000,\)"):
        outside.write_csv(short, tmp_path / "s.csv", outside.MP_DQN, venv_prefix())
    assert not (tmp_path / "s.csv").exists()
    good = fake_run_here(tmp_path / "good", {0: np.array([50.0])})
    with pytest.raises(ValueError, match="give --venv, the venv that ran it"):
        outside.write_csv(good, tmp_path / "g.csv", outside.MP_DQN)
    with pytest.raises(ValueError, match="no bin/python there"):
        outside.write_csv(good, tmp_path / "g.csv", outside.MP_DQN, tmp_path)
    (good / "goal" / "MPDQN" / "MPDQN0.npy").unlink()
    with pytest.raises(ValueError, match=r"has no training returns MPDQN0\.npy"):
        outside.write_csv(good, tmp_path / "g.csv", outside.MP_DQN, venv_prefix())
    with pytest.raises(ValueError, match="holds no cycraig/MP-DQN result files"):
        outside.write_csv(tmp_path / "none", tmp_path / "g.csv", outside.MP_DQN, venv_prefix())
    assert not (tmp_path / "g.csv").exists()


def test_the_cli_names_a_missing_venv_and_exits_non_zero(tmp_path: Path) -> None:
    ref = fake_run_here(tmp_path / "ref", {0: np.array([50.0])})
    done = subprocess.run(
        [sys.executable, "-m", "benchmark", "import", "mp-dqn", str(ref), "--write-csv",
         str(tmp_path / "m.csv"), "--results", str(tmp_path / "store")],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert done.returncode != 0 and "give --venv" in done.stderr
    assert not (tmp_path / "m.csv").exists() and not (tmp_path / "store").exists()
    with pytest.raises(ValueError, match=r"--venv is for a source run here \(mp-dqn, mp-dqn-on"):
        outside.write_csv(fake_results(tmp_path / "her"), tmp_path / "h.csv", venv=venv_prefix())
    done = subprocess.run(
        [sys.executable, "-m", "benchmark", "import", "mp-dqn", str(tmp_path / "m.csv"), "--venv",
         str(venv_prefix()), "--results", str(tmp_path / "store")],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert done.returncode != 0 and "--venv goes with --write-csv" in done.stderr


@pytest.mark.parametrize(
    ("path", "source"),
    [
        (MPDQN_DATA, outside.MP_DQN),
        (ON_OURS_DATA, outside.MP_DQN_ON_OURS),
        (PLATFORM_DATA, outside.MP_DQN),
        (PLATFORM_ON_OURS_DATA, outside.MP_DQN_ON_OURS),
    ],
)
def test_the_committed_run_of_mp_dqns_code_is_whole_and_says_what_its_files_said(
    tmp_path: Path, path: Path, source: outside.OutsideSource
) -> None:
    """Every seed of data/outside/mpdqn_goal.csv and mpdqn_platform.csv (their envs) and
    mpdqn_{goal,platform}_on_ours.csv (our envs) trained the script's 20,000 episodes (200
    windows of 100) and has its 1000 evaluation returns, from which its success and mean
    return follow;
    a CSV holds one task, the source names that task's env and lists exactly the files behind
    the rows (and for our env the launcher as committed), and the CLI imports them as runs
    of the source's experiment."""
    data = outside.read_csv(path)
    described = json.loads(path.with_suffix(".source.json").read_text())
    assert (described["repository"], described["commit"]) == ("cycraig/MP-DQN", source.commit)
    assert described["venv"]["packages"]["gym"] == "0.10.5"
    ((task,),) = [{t for t, _ in data}]
    assert set(data) <= {(task, "MPDQN"), (task, "PDQN")}
    spec = source.tasks[task]
    if source.by_launcher:
        files = (described["launcher"]["path"], *described["launcher"].get("built_on", []))
        assert files == spec.launcher
        assert described["launcher"]["sha256"] == outside.launcher_sha256(files)
        assert described["venv"]["packages"]["gymnasium"]
    else:
        assert (described["env_repository"], described["env_commit"]) == (
            spec.env_repository,
            spec.env_commit,
        )
    expected_files = set()
    for (task, algo), seeds in data.items():
        assert sorted(seeds) == list(range(len(seeds)))
        for seed, kinds in seeds.items():
            returns = kinds["eval_episode_return"]
            assert returns.size == 1000 and kinds["avg_acc"].size == 200
            assert kinds["eval_success_rate"][0] == source.tasks[task].succeeded(returns).mean()
            assert kinds["eval_return"][0] == pytest.approx(returns.mean(), rel=1e-12)
            expected_files |= {
                f"{task}/{algo}/{algo}{seed}.npy",
                f"{task}/{algo}/{algo}{seed}e.npy",
            }
    assert {f["path"] for f in described["files"]} == expected_files
    done = subprocess.run(
        [sys.executable, "-m", "benchmark", "import", source.key, str(path), "--results",
         str(tmp_path)], capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    seeds = load_results(tmp_path).seeds
    for task, algo in data:
        run = seeds[seeds["label"] == source.label(algo)].sort_values("seed")
        finals = [data[(task, algo)][s]["eval_success_rate"][0] for s in sorted(run["seed"])]
        assert list(run["final_success"]) == finals and len(finals) == len(data[(task, algo)])
