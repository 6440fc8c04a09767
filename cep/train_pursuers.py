"""``python -m cep.train_pursuers``: pursuers that learn; the code lives in :mod:`cep.runs.train_pursuers`."""

from cep.runs.train_pursuers import main

if __name__ == "__main__":
    main()
