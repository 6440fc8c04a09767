# SR2L: SAC with the potential-field scaffold of Algorithm 1 (see agent.scaffold in cep/config.py).
name: sr2l
