"""The engines against the ideal hybrid model and the analytic model, for every robot: ``walker-mj compare``'s report
(:mod:`walker_mj.compare.registry_report`) and the measures it is built from, one module each."""
