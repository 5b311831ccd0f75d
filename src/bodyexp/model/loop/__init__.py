"""The compiled loop: the arrays it reads, perception, learning, the step functions,
batched worlds."""
