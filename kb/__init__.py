"""qsn3d kb."""
