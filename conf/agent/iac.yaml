# Independent actor-critic: plain SB3 SAC on the paper's state and reward.
name: iac
