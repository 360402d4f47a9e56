"""Missions shipped with the simulator: scenario files in phases (``hilare mission``)."""

from pathlib import Path

MISSIONS = Path(__file__).resolve().parent
DEFAULT_MISSION = MISSIONS / "lab.yaml"
"""The default mission behind ``make demo``: Pilo with Avoid, Band and SBC in the lab."""
