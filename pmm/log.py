"""Progress messages, printed once (by rank 0)."""

from __future__ import annotations

import logging
import sys

logger = logging.getLogger("pmm")


def setup_logging(rank: int, quiet: bool) -> None:
    """Rank 0 prints progress and warnings (INFO) to stdout; with ``quiet`` nothing (the
    warnings are still in summary.json ``warnings``; errors are printed by pmm.agree, not
    logged). Other ranks print nothing."""
    logger.handlers.clear()
    handler = logging.StreamHandler(sys.stdout)
    handler.setFormatter(logging.Formatter("pmm: %(message)s"))
    logger.addHandler(handler)
    logger.propagate = False
    if rank != 0 or quiet:
        logger.setLevel(logging.CRITICAL + 1)
    else:
        logger.setLevel(logging.INFO)
