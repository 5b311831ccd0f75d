"""The model and its compiled loop, in layers: the world, the loop that steps it, the
learners, and runs of them."""
