"""What every process of the project shares that is not the protocol: one-line command-line errors
(`cli_errors.py`), the benchmarks' measurement helper (`measurement.py`) and the atomic file writer
(`atomic_files.py`)."""
