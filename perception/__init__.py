"""qsn3d perception."""
