"""Independent references the tests check the package against (not part of walker_mj)."""
