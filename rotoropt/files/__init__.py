"""Files on disk: atomic result writers, checked input reading, TOML, the results-folder policy."""
