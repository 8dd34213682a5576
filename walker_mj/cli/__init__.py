"""Command line interface (``walker-mj``)."""
