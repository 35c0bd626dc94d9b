"""The command line: Hydra's entry point around the experiments, its callbacks, one-line errors."""
