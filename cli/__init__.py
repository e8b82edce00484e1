"""The ``visiwalk`` command-line interface (I/O, JSON, plots live here)."""
