"""arbench control layer: atomic skills, the CLIK controller, the simulated robot and contact model."""
