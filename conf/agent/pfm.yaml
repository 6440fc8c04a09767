# The potential field planner alone: no training, evaluated through the same run machinery.
name: pfm
