"""Analytic models: the generic planar model of a described biped (:mod:`walker_mj.model.planar`)."""
