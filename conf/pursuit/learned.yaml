# Pursuers that learned (python -m cep.train_pursuers): one shared policy commands each from what it senses.
# pursuit.model: that command's run folder (required).
_target_: cep.agents.learned_pursuit.LearnedPursuit
model: ???
pursuer_rays: 16
base: null  # the strategy a residual policy adds to: read from the run's config.yaml
