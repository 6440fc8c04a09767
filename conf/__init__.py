"""The Hydra configs of ``python -m cep.train`` and ``python -m cep.evaluate``, shipped as the package ``cep.conf``.

Hydra reads them through ``pkg://cep.conf`` (:func:`cep.runs.config.hydra_entry`); ``cep.runs.config.CONF_DIR``
is this folder on disk, wherever the package is installed.
"""
