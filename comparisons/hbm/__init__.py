"""The ``prsa hbm`` job: steady-state nonlinear FRFs by harmonic balance on the reduced
preloaded model (:mod:`.solve`), their independent check by Exudyn steady states in the
time domain (:mod:`.check`), and their figures (:mod:`.plots`).  The solver itself is
:mod:`mbs_models.steady_state`."""
