"""The Hydra configs of ``python -m cep.train`` and ``python -m cep.evaluate``, shipped as the package ``cep.conf``.

Hydra reads them through ``pkg://cep.conf`` (:func:`cep.runs.command_line.hydra_entry`); ``cep.runs.groups.CONF_DIR``
is this folder on disk, wherever the package is installed.
"""
