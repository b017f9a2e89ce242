"""The physical model: rail, support, dampers, the track and the load case."""
