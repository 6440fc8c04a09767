# The strongest pursuers cep has trained: the generation of scripts/studies/learn_back.py that its evaders escape
# least on the tuning bank (docs/results/learn-back.md); one PPO policy shared by every pursuer, a residual on the
# interceptors (the run's learn.base, read from its config.yaml). The path is relative to the repository.
_target_: cep.agents.learned_pursuit.LearnedPursuit
model: results/learn_back/strongest
pursuer_rays: 16
name: strongest
base: null  # the strategy a residual policy adds to: read from the run's config.yaml
