"""The engines: the ideal hybrid model, MuJoCo, Drake, the compliant-contact theory, MuJoCo Warp."""
