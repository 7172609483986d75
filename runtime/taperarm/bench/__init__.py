"""``taperarm bench``: speed as ratios against a reference run in the same process (one module per layer measured)."""
