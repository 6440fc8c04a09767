# The strongest pursuers of the learn-back study whose pursuers learned from scratch (scripts/studies/learn_back.py
# --pursuer-base none: results/learn_back/plain/, docs/results/learn-back.md); one PPO policy shared by every
# pursuer. The path is relative to the repository.
_target_: cep.agents.learned_pursuit.LearnedPursuit
model: results/learn_back/plain/strongest
pursuer_rays: 16
name: strongest_plain
base: null  # the strategy a residual policy adds to: read from the run's config.yaml
