# SR2L: SAC with a planner as its scaffold (Algorithm 1; the keys of agent.scaffold: cep/agents/sr2l.py, Scaffold).
name: sr2l
