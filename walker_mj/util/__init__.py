"""Small utilities: atomic file writes, progress reporting."""
