# @package _global_
# The defaults as a named experiment, so a sweep can run them beside the ablations.
{}
