"""Data files of the package: the system files (systems/), the pose and case catalogue (cases.toml), the
study configurations (reproduce.toml, calibration.toml) and the thesis tables (thesis_tables.toml)."""
