# The planner alone (planner=<name>, conf/planner/): no training, evaluated through the same run machinery.
name: planner
