# @package _global_
# One knob against the default: the rays in the evader's heading frame (the paper's Fig. 4 axis) instead of the
# world frame of the action.
env:
  ray_frame: heading
