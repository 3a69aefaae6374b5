"""Progress messages, printed once (by rank 0)."""

from __future__ import annotations

import logging
import sys

logger = logging.getLogger("pmm")


def setup_logging(rank: int, quiet: bool) -> None:
    """Rank 0 prints INFO (WARNING when quiet) to stdout; other ranks print only errors."""
    logger.handlers.clear()
    handler = logging.StreamHandler(sys.stdout)
    handler.setFormatter(logging.Formatter("pmm: %(message)s"))
    logger.addHandler(handler)
    logger.propagate = False
    if rank != 0:
        logger.setLevel(logging.CRITICAL + 1)
    else:
        logger.setLevel(logging.WARNING if quiet else logging.INFO)
