"""Who acts: the potential-field planner, SR2L (SB3's SAC with the scaffold of Algorithm 1), and the one
policy protocol that evaluation, rollouts and figures play."""
