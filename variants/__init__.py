"""Variants of our algorithms that each take one choice of another codebase, for the
experiments that locate a disagreement with that codebase (docs/experiments.md). They reach
the benchmark as a researcher's own algorithm does (``package.module:Class``), so they are
outside the training code: adding one trains nothing else again."""
