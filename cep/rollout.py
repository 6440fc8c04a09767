"""``python -m cep.rollout``: the rollout command; the code lives in :mod:`cep.runs.rollout`."""

from cep.runs.rollout import main

if __name__ == "__main__":
    main()
