"""What users run, one package per kind of job.

=============  ===============================================================
``cli``        the ``prsa`` command line (parsing and printing only)
``studies``    stiffness, modes, parameter studies, cross-check, verification
``frf``        time-domain FRF runs of the Exudyn model and their processing
``hbm``        harmonic-balance FRFs and their time-domain check
``sweeps``     design-space sweeps on Dask or a process pool
``measured``   measured FRF files and the comparison with the model
``report``     the main job, ``prsa report``
``output``     tables, figures and stdout at the edges
``runtime``    errors, worker processes, checkpoints and locks
=============  ===============================================================

Data flows one way: ``runtime`` and ``output`` import nothing of the others; ``cli`` and
``report`` import the job packages, never the reverse (checked by
``tests/test_architecture.py``).
"""
