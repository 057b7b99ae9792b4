"""Tolerance studies (``prsa tolerance``): random manufacturing errors of a tolerance class
(:mod:`mbs_models.tolerance_classes`) sampled with a seed, every sample's load share,
stiffness, frequencies and contact-loss forces computed on the sweep engine
(:mod:`comparisons.sweeps.engines`, :mod:`comparisons.sweeps.store`: Dask, a process pool or
serially, every sample saved as it returns, resumable): the study and its samples
(:mod:`.spec`), what is computed per sample (:mod:`.jobs`), the run with its table and
percentiles (:mod:`.run`) and the figures (:mod:`.plots`).  docs/tolerance.md."""
