"""The main job (``prsa report``): what it computes and how it is written (:mod:`.job`),
and its sections, each built from typed results (:mod:`.sections`,
:mod:`.hbm_sections`, :mod:`.chain_sections`, :mod:`.tolerance_sections`,
:mod:`.actuator_sections`)."""
