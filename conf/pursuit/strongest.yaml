# The strongest pursuers cep has trained: the generation of scripts/studies/learn_back.py that its evaders escape
# least (docs/results/learn-back.md); one PPO policy shared by every pursuer. The path is relative to the repository.
_target_: cep.agents.learned_pursuit.LearnedPursuit
model: results/learn_back/plain/strongest
pursuer_rays: 16
name: strongest
