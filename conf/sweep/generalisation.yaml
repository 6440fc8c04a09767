# @package _global_
# Generalisation: one policy trained in rect200, evaluated in the circle and the non-convex arenas, 1000 episodes each.
#   python -m cep.evaluate -m sweep=generalisation agent=sr2l model=<run folder>
#   python -m cep.evaluate -m sweep=generalisation agent=planner
defaults:
  - override /hydra/launcher: joblib

eval:
  episodes: 1000

hydra:
  sweep:
    dir: outputs/generalisation/${agent.name}
    subdir: ${arena.kind}
  sweeper:
    params:
      arena: rect200,circle,l_shape,star
