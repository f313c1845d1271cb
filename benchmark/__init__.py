"""Training loop, evaluation and the command line of PAMDP-Bench (``python -m benchmark``)."""
