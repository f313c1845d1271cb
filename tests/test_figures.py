"""Figures drawn from synthetic results stores, without a display."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import matplotlib.image as mpimg
import pytest

from paper_figures import figures, style
from paper_figures.__main__ import main
from paper_figures.load import load_results
from paper_figures.synthetic import paper_like_store, write_job

ENV = "PAMDP/UAVNav-v0"

# name -> figure size (in): the sizes the figure functions use
EXPECTED = {
    "fig3": (style.DOUBLE_COLUMN, 2.5),
    "fig4": (style.DOUBLE_COLUMN, 2.5),
    "fig5": (style.SINGLE_COLUMN, 3.5),
    "curves_obstacles": (style.DOUBLE_COLUMN, 2.6),
    "aggregate_fig3": (style.DOUBLE_COLUMN, 2.4),  # 3 algorithms, one legend row
    "aggregate_fig4": (style.DOUBLE_COLUMN, 2.52),  # 4: 0.28 in per algorithm
    "aggregate_obstacles": (style.DOUBLE_COLUMN, 2.4),
    "trajectories_UAVNavObstacles-v0_HER-PDQN": (style.SINGLE_COLUMN, 3.5),
}


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, figures.FigureLog]:
    root = paper_like_store(tmp_path_factory.mktemp("store") / "results")
    out = tmp_path_factory.mktemp("figs")
    log = figures.build_figures(load_results(root), out, verbose=False)
    return root, out, log


def test_every_figure_is_written_as_png_and_pdf_of_the_expected_size(built) -> None:
    _, out, log = built
    assert sorted(f["name"] for f in log.made) == sorted(EXPECTED)
    assert log.skipped == []
    for name, (width, height) in EXPECTED.items():
        png, pdf = out / f"{name}.png", out / f"{name}.pdf"
        assert png.stat().st_size > 1000 and pdf.stat().st_size > 1000, name
        assert pdf.read_bytes().startswith(b"%PDF"), name
        image = mpimg.imread(png)
        assert image.shape[:2] == style.png_size(width, height), name
        assert image.ndim == 3 and image.shape[2] in (3, 4)
        assert image[..., :3].std() > 0.01, f"{name} is blank"


def test_pngs_carry_no_software_or_time_and_pdfs_no_creation_date(built) -> None:
    _, out, _ = built
    png = (out / "fig3.png").read_bytes()
    assert b"Software" not in png and b"tIME" not in png
    pdf = (out / "fig3.pdf").read_bytes()
    assert b"CreationDate" not in pdf
    assert matplotlib.get_backend().lower() == "agg"


def test_figures_json_lists_captions_with_the_stated_smoothing(built) -> None:
    _, out, _ = built
    doc = json.loads((out / "figures.json").read_text())
    captions = {f["name"]: f["caption"] for f in doc["figures"]}
    assert "trailing 10-episode moving average" in captions["fig3"]
    assert "(c) P-DQN 1000" in captions["fig3"]
    assert "HER-PDQN: 3, P-DQN: 3, P-DQN 1000: 3" in captions["fig3"]
    assert "m = 2, 4, 8, 32" in captions["fig4"]
    assert "random policy = 0, scripted controller = 1" in captions["aggregate_obstacles"]
    assert "probability that HER-PDQN scores higher" in captions["aggregate_obstacles"]
    assert "1 turn and 40 forward actions" in captions["fig5"]
    assert doc["figures"][0]["files"] == ["fig3.png", "fig3.pdf"]


def test_figures_are_byte_identical_for_the_same_inputs(built, tmp_path: Path) -> None:
    root, first, _ = built
    results = load_results(root)
    again = tmp_path / "again"
    figures.fig5(results, again)
    figures.aggregate(results, again, "obstacles", formats=("png",))  # bootstrap CI bands
    for name in ("fig5.png", "fig5.pdf", "aggregate_obstacles.png"):
        assert (again / name).read_bytes() == (first / name).read_bytes(), name


def test_cli_on_an_including_experiment_skips_what_is_missing(tmp_path: Path, capsys) -> None:
    """A `quick`-like store: fig3's runs labelled "fig3/...", no long run, no fig4, no
    trajectory, no references."""
    root = tmp_path / "r"
    for label in ("fig3/HER-PDQN", "baselines/HER-PDQN"):
        write_job(root, "quick", ENV, label, [0, 1], success=lambda s, e: e / 20)
    write_job(
        root, "quick", ENV, "fig3/P-DQN", [0, 1], success=lambda s, e: 0.0, her=None, diverged=[1]
    )
    out = tmp_path / "figs"
    assert main(["figures", "--results", str(root), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "skipped fig4: experiment 'fig4' has no finished jobs" in printed
    assert "skipped fig5: trajectories/fig5.json is absent" in printed
    doc = json.loads((out / "figures.json").read_text())
    assert {s["name"] for s in doc["skipped"]} == {"fig4", "fig5"}
    assert not (out / "fig4.png").exists() and not (out / "fig5.png").exists()
    assert sorted(f["name"] for f in doc["figures"]) == ["aggregate_quick", "curves_quick", "fig3"]
    captions = {f["name"]: f["caption"] for f in doc["figures"]}
    assert "experiment 'quick'" in captions["fig3"]
    # names recomputed among fig3's runs: "HER-PDQN", not the clashing full labels
    assert "seeds per run: HER-PDQN: 2, P-DQN: 1." in captions["fig3"]  # 1 diverged
    assert "Diverged seeds (excluded): P-DQN on UAVNav-v0: 1." in captions["curves_quick"]
    assert "(c)" not in captions["fig3"]  # no long run: two panels, same figure size
    assert mpimg.imread(out / "fig3.png").shape[:2] == style.png_size(style.DOUBLE_COLUMN, 2.5)
    # without references.csv the aggregate uses raw success rates and says so
    assert "raw success rates" in captions["aggregate_quick"]
    assert "references.csv missing" in captions["aggregate_quick"]
    assert main(["figures", "--results", str(tmp_path / "nothing")]) == 2


def test_style_colours_and_order_are_fixed() -> None:
    assert style.colour("fig3/HER-PDQN") == style.colour("HER-PDQN") == style.OKABE_ITO["blue"]
    assert style.colour("Unknown algo") == style.colour("Unknown algo")
    assert style.colour("Unknown algo") in style.OKABE_ITO.values()
    assert style.linestyle("P-DQN") == "--" and style.linestyle("HER-MP-DQN") == "-"
    labels = ["Random", "HER-PDQN m=32", "P-DQN 1000", "HER-PDQN m=4", "P-DQN", "HER-PDQN m=2"]
    assert style.sort_labels(labels) == [
        "HER-PDQN m=2",
        "HER-PDQN m=4",
        "HER-PDQN m=32",
        "P-DQN",
        "P-DQN 1000",
        "Random",
    ]
    assert style.png_size(style.SINGLE_COLUMN, 3.5) == (1050, 1050)
