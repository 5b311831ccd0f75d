"""Pictures and pages: the one drawing of world and robots, the figures, plots, animations
and the report."""
