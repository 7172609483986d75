"""Studies built on the model: calibration, the errata what-if, parameter sweeps and the reproduce report."""
