"""Process-level services: Ctrl-C and kill handling, progress bars."""
