"""The ``hilare`` command."""
from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    print("hilare: no command yet", file=sys.stderr)
    return 2
