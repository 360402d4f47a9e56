"""US: the 32-sonar ring — acquisition, per-side segmentation, monitoring ([K] annex B.1-B.2)."""
