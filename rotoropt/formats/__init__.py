"""Readers and writers for the field's file formats (AeroDyn, OpenFAST, windIO, CSV, TOML, ROSCO).

Entry points: :func:`~rotoropt.formats.turbine.load_turbine` (a turbine by name or file)
and :func:`~rotoropt.formats.polarfile.read_polar_file` (a polar in any format).
Shared text handling sits at the bottom, each format above it:

* ``textfile`` (lines, tokens, numbers, keyword lines), ``polarformat`` (which polar
  format a file holds), ``windio_yaml`` (YAML walked with key-path errors);
* ``aerodyn_polar``, ``aerodyn_blade``, ``csvpolar`` → ``polarfile``;
* ``windio_airfoils`` → ``windio`` → ``windio_writer``; ``windio_examples`` (the windIO
  package's example turbines and what their repositories add);
* ``openfast`` (AeroDyn primary / ElastoDyn / ``.fst`` reader), ``openfast_writer``;
* ``turbine_toml`` (rotoropt's turbine files), ``turbine`` (one entry point for all);
* ``rosco`` (Cp/Ct/Cq tables), ``operating_table`` (CSV tables of operating points).
"""
