"""Time-domain FRF runs of the Exudyn model (``prsa frf``): excitation signals
(:mod:`.excitation`), the run's plan and checks (:mod:`.spec`), one job per mode and
amplitude (:mod:`.jobs`), the whole run with checkpoints, resume and worker pools
(:mod:`.runs`), its cost estimate (:mod:`.cost`), FRF processing and modal identification
(:mod:`.processing`, :mod:`.identification`), envelopes, backbones and jumps
(:mod:`.nonlinear`), the typed results (:mod:`.results`) and the figures (:mod:`.plots`)."""
