"""For people and for other programs: the command line, the PettingZoo and TorchRL envs,
BenchMARL tasks, the site."""
