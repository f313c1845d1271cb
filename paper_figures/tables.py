"""Every table of a results root, into ``<results>/tables/`` (``python -m paper_figures
tables``):

- ``summary.{md,csv,tex}``: :mod:`paper_figures.summary_table`;
- ``claims.{md,csv}``: :mod:`paper_figures.claims`;
- ``multi_agent.{md,csv}``: :mod:`paper_figures.multi_uav_table`, only if experiment
  ``multi_agent`` has finished jobs (see :func:`paper_figures.load.multi_agent_missing`).

Deterministic: rows are sorted, floats are written with fixed decimals (``-0`` as ``0``),
bootstraps use ``np.random.default_rng(0)`` afresh for every interval
(:mod:`paper_figures.metrics`), and files end with one newline. The same inputs give the
same bytes.
"""

from __future__ import annotations

from pathlib import Path

from paper_figures.claims import write_claims
from paper_figures.load import Results
from paper_figures.multi_uav_table import write_multi_agent
from paper_figures.summary_table import write_summary


def write_tables(results: Results, out_dir: Path | None = None) -> list[Path]:
    """Write summary and claims tables, and the multi-UAV table if experiment ``multi_agent``
    has results, into ``out_dir`` (default ``<results>/tables``)."""
    out_dir = Path(out_dir) if out_dir is not None else results.root / "tables"
    return (
        write_summary(results, out_dir)
        + write_claims(results, out_dir)
        + write_multi_agent(results, out_dir)
    )
