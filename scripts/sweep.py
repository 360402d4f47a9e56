#!/usr/bin/env python3
"""The randomised sweep (issue 8): seeded random worlds and goals through Pilo + Avoid and
through Band (diff-drive metric by default); prints a line per run and a summary, writes
everything to a JSON file, and exits 1 when any run collided (failures to reach a goal are
counted, not fatal).

    scripts/run.sh python scripts/sweep.py --seeds 0-19 --out sweep.json
    scripts/run.sh python scripts/sweep.py --seeds 0-9 --modes band,band_dd --out /tmp/band.json
    scripts/run.sh python scripts/sweep.py --seeds 0-1 --preset short --out /tmp/sweep.json

See :mod:`hilare_sim.sweep` and :mod:`hilare_sim.sweep_worlds`.
"""

from __future__ import annotations

import sys

from hilare.testing import isolate_ros_environment

if __name__ == "__main__":
    isolate_ros_environment()  # a private ROS domain, localhost only: runs beside others
    from hilare_sim.sweep import main

    sys.exit(main())
