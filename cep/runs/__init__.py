"""How runs are made: the typed config and Hydra entry, training, evaluation on a paired seed bank, the one
episode runner, checkpoints, the model chosen by validation and run records."""
