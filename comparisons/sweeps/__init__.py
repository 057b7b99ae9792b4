"""Design-space sweeps (``prsa sweep``): the spec and its points (:mod:`.spec`), the job
run at each point (:mod:`.jobs`), the engines that run them (Dask, a process pool, serial:
:mod:`.engines`, with the Dask worker preload :mod:`.worker`), the on-disk store
(:mod:`.store`), the run and its result table (:mod:`.run`), and the maps (:mod:`.plots`)."""
