"""Command-line entry points (console script ``upright``, and the work behind train.py / eval.py)."""
