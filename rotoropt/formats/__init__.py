"""Readers and writers for the field's file formats (AeroDyn, windIO, CSV, TOML, ROSCO)."""
