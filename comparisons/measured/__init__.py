"""Measured FRFs: UFF 58 and CSV files in and out (:mod:`.files`), and a measured FRF
against the model's linear receptance (``prsa compare``, :mod:`.compare`)."""
