"""Linear and quasi-static studies of a design: the stiffness summary (``prsa stiffness``,
:mod:`.stiffness`), modes (``prsa modes``, :mod:`.modes`), parameter studies (``prsa
study``, :mod:`.parameter_study`), the Exudyn-against-linear cross-check (:mod:`.crosscheck`),
the analytic verification (``prsa verify``, :mod:`.verify`), the readings of the study
(:mod:`.readings`) and the figures of these (:mod:`.plots`, :mod:`.physics_plots`)."""
