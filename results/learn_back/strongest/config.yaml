cep_config_version: 1
arena:
  kind: rectangle
  width: 200.0
  height: 200.0
  center: null
  radius: null
  resolution: null
  n_sides: null
  rotation: null
  size: null
  notch: null
  n_points: null
  outer_radius: null
  inner_radius: null
  vertices: null
  path: null
agent:
  name: sr2l
  sac:
    learning_rate: 0.0003
    buffer_size: 100000
    batch_size: 256
    gamma: 0.001
    tau: 0.005
    learning_starts: 1000
    train_freq: 1
    gradient_steps: 1
    ent_coef: auto
    net_arch:
    - 256
    - 256
    n_steps: 1
  scaffold:
    beta: 0.0
    epsilon: 1.0e-06
    store_action: actor
    planner_reward: penalised
    comparator: estimator
    fade_steps: null
    fade: hard
    reward: estimate
    counterfactuals: 0
    counterfactual_noise: 0.3
    imitate: 1.0
    dagger: 0.0
    imitate_on: takeovers
    lookahead: 2
    lookahead_capture_cost: 10.0
planner:
  _target_: cep.agents.planner.PotentialField
  k_p: 1.0
  k_b: 10.0
pursuit: null
env:
  evader_max_speed: 15.0
  pursuer_min_speed_fraction: 0.5
  pursuer_sensing_radius: 10.0
  pursuer_sensing_radius_min: null
  dt: 0.1
  t_max: 300
  capture_radius: 1.0
  pursuer_radius: 1.0
  n_rays: 72
  lidar_weight: 1.0
  boundary_weight: 1.0
  k_s: 1.0
  max_boundary_distance: null
  start_center:
  - 0.0
  - 0.0
  start_size: 20.0
  ray_frame: world
  observation: channels
  reward_sign: -1.0
  escape_bonus: 0.0
  capture_penalty: 0.0
eval:
  episodes: 200
  bank: tuning
  seed: null
  batch: null
  policy: actor
pursuers: 50
seed: 1
speed_ratio: 1.0
sensing_ratio: 1.0
torch_threads: 1
device: cpu
learn:
  timesteps: 3000000
  learning_rate: 0.0003
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  net_arch:
  - 64
  - 64
  n_envs: 1
  pursuer_rays: 16
  closing_weight: 0.0
  capture_reward: 1.0
  escape_penalty: 1.0
  evader_model: outputs/learn_back/seed1/evader_g2
  base: intercept
  log_std_init: -1.0
