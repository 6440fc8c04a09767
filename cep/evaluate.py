"""``python -m cep.evaluate``: the evaluation command; the code lives in :mod:`cep.runs.evaluate`."""

from cep.runs.evaluate import main

if __name__ == "__main__":
    main()
