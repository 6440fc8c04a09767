# @package _global_
# study/mixture with expert iteration (beyond the paper, docs/results/benchmark.md): the distillation run five
# times, each one's teacher the deployed policy (the distilled actor with its scaffold) of the model the one before
# distilled; the iteration whose actor alone escapes most of the validation's episodes becomes model.zip.
defaults:
  - /experiment/study/mixture

train:
  distil_iterations: 5
