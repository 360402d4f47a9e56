"""US_VIR: virtual sonar (and laser-type) measures computed from the known map ([K] §2.3.1)."""
