"""Problem files: the records of a design, schedule or design+schedule run and their TOML reader."""
