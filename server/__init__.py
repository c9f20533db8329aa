"""qsn3d server."""
