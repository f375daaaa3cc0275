"""Execution on the service side: the world model from package + cell, the plan's tasks for the executor,
the recovery policy, and the runs the API starts (worker threads, records on disk, rows in the database)."""
