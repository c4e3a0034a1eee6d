"""Constraint studies: one problem solved along a sweep, with its store, executors and report.

Read top to bottom: :mod:`~rotoropt.study.store` (the points on disk),
:mod:`~rotoropt.study.points` (one point solved in a worker), :mod:`~rotoropt.study.spec`
(the study file and its sweeps), :mod:`~rotoropt.study.executors` (serial, process pool,
Dask), :mod:`~rotoropt.study.report` (table, fronts, summary) and
:mod:`~rotoropt.study.driver` (:func:`~rotoropt.study.driver.run_study`).
"""
