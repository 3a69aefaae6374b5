"""Verification: error against run time on the reference problems (BENCHMARKS.md), and
stability on stiff and extreme cases. Run it with ``python -m pmm.verify``."""
