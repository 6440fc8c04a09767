"""``python -m cep.train``: the training command; the code lives in :mod:`cep.runs.train`."""

from cep.runs.train import main

if __name__ == "__main__":
    main()
