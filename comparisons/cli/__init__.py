"""The ``prsa`` command line: parsing and printing only, one module per command; the
entry point and error boundary are :func:`comparisons.cli.main.main`."""
