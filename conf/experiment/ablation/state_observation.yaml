# @package _global_
# One knob against the default: the paper's observation, Eq. (state), the LIDAR and boundary levels summed per ray
# and scaled by t_f, instead of the two sensors and t_f side by side.
env:
  observation: state
