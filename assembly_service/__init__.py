"""arbench process layer: the HTTP planner service, its persistence, graphs, planner and CLI."""
