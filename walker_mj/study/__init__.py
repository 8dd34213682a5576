"""Studies that map MuJoCo's agreement with the ideal hybrid model over its settings."""
