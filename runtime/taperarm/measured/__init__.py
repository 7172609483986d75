"""Measured data: accelerometer records, modal identification from them, measured-against-simulated comparison and
synthetic records.  Imports the layers up to :mod:`taperarm.transient`."""
