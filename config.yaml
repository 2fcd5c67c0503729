# hypember: the whole experiment in one file (the single source of truth).
# Base values are the paper's (docs/PROTOCOL.md); a scale below only overrides budgets, sizes and,
# where a budget a hundred times shorter needs it, learning rates. Select with --config scale=NAME.
scale: quick
# What a run trains and evaluates: null for every environment / algorithm below, or a list of
# names (a scale that studies a few agents, such as `wide`, names them; the rest is dropped).
subset: {envs: null, algorithms: null}
# Modules imported before anything is built, each registering more agents (hypember.registry).
plugins: []

runtime:
  device: auto        # auto | cpu | cuda (auto: CUDA when present)
  precision: fp32     # fp32 | bf16 (bfloat16 autocast of the networks)
  threads: 1          # torch threads per job (rules run with threads: 1)
  compile: false      # torch.compile the networks (inductor): off, it loses on CPU at quick size (docs/performance.md)

# Each environment is one class, which declares its gymnasium id, its noise and misspecification,
# its classical controller and its fixed-case figure (hypember.envs.BatchedEnv); a new one is its
# class here, its kwargs, and an entry in each per-environment map below.
envs:
  ks:
    class: hypember.envs.ks:KSVecEnv
    kwargs:
      L: 22.0
      n_grid: 64
      dt: 0.1
      substeps: 15
      frameskip: 2
      max_courant: 0.5              # finer substeps where h max|y| k_max would exceed it (never on the attractor)
      burn_in: 100.0
      max_steps: 999
      n_actuators: 8
      actuator_width: 0.8
      ic_amplitude: 0.5
      ic_indices: [4, 44]
      ic_noise: 0.1
      action_cost: 0.1
      mu_sampling: grid             # training: uniform over the grid below
      mu_grid: [-0.225, 0.225, 0.025]
      mu_range: [-0.25, 0.25]
    eval_kwargs: {mu_sampling: uniform, max_steps: 999}   # evaluation: mu ~ U(mu_range), full episodes
  gyre:
    class: hypember.envs.gyre:GyreVecEnv
    kwargs:
      A: 0.1
      dt: 0.1
      max_speed: 0.4
      max_steps: 801
      target_radius_sq: 0.005
      action_cost: 0.4
      beta_range: [0.1, 0.4]
      omega_range: [0.5, 2.0943951023931953]
      x_range: [0.1, 1.9]
      y_range: [0.1, 0.9]
    eval_kwargs: {max_steps: 801}       # evaluation always runs the full episode

training:
  seeds: [0, 1, 2, 3, 4]
  episodes: {ks: 1000, gyre: 5000}
  warmup_episodes: 50
  updates_per_episode: {ks: 100, gyre: 100}
  batch_size: 256
  replay_size: 1000000
  checkpoint_every: 10    # episodes between atomic checkpoints
  log_every: 10           # episodes between progress lines
  # Evaluation during training: every eval_every episodes the deterministic policy (mean, and an
  # ensemble's headline UA selection) runs eval_episodes full-length evaluation episodes, drawn
  # from eval_seed (common random numbers, not the sweeps' episodes; no training stream used).
  eval_every: {ks: 100, gyre: 500}
  eval_episodes: 10
  eval_seed: 4242

# Shared by every algorithm; an algorithm block may override any of them. Each algorithm is an
# agent of hypember.registry, which gives its family (TD3 or ensemble SAC) and network types.
agent_defaults:
  gamma: 0.99
  tau: 0.005
  policy_delay: 2     # TD3 family: actor and target updates every 2nd; the sunrise family overrides it
  # null: the networks see the raw observation (the paper). c > 0: they see c tanh(o / c), which
  # bounds what a critic meets outside the visited states (the gyre's particle may leave the box,
  # where the hypernetwork critics extrapolate like a polynomial: docs/studies.md#obs_squash).
  obs_squash: null

algorithms:
  td3:
    actor: {type: mlp, hidden: [256, 256]}
    critic: {type: mlp, hidden: [256, 256]}
    critic_loss: mse
    actor_lr: 3.0e-4
    critic_lr: 3.0e-4
    explore_noise: 0.1
    target_noise: 0.0   # no target smoothing: the paper's target, the authors' code
    noise_clip: 0.0
  hyperl:
    actor: {type: hyper, trunk: [256, 512, 1024], blocks: 2, generated: [256]}
    critic: {type: hyper, trunk: [256, 512, 1024], blocks: 2, generated: [256]}
    critic_loss: huber
    actor_lr: 1.0e-6
    critic_lr: 5.0e-5
    obs_squash: null    # a scale may set it per environment ({gyre: 3.0}): the hypernetworks' inputs
    explore_noise: 0.1
    target_noise: 0.0   # no target smoothing: the paper's target, the authors' code
    noise_clip: 0.0
  polyl0_td3:
    actor: {type: poly, degree: 2, drop_rate: 0.2, temperature: 0.6666666666666666,
            stretch: [-0.1, 1.1], l0_weight_decay: 1.0e-5, l0_penalty: 1.0e-3,
            adamw_weight_decay: 0.01}   # the authors' AdamW (lr 1e-3, weight decay 0.01)
    critic: {type: mlp, hidden: [256, 256]}
    critic_loss: mse
    actor_lr: 1.0e-3
    critic_lr: 3.0e-4
    explore_noise: 0.1
    target_noise: 0.0   # no target smoothing: the paper's target, the authors' code
    noise_clip: 0.0
  sunrise:
    policy_delay: 1     # actors and entropy coefficients every update (Algorithm 1, the authors' code)
    target_delay: 2     # the target critics' soft update every 2nd update (the paper's "target delay")
    ensemble_size: 5
    actor: {type: mlp, hidden: [1024, 1024]}
    critic: {type: mlp, hidden: [1024, 1024]}
    critic_loss: mse
    actor_lr: 1.0e-4
    critic_lr: 1.0e-4
    alpha_lr: 1.0e-4
    init_alpha: 0.1
    log_std_bounds: [-10.0, 2.0]
    ucb_eta: 5.0
    bellman_temperature: 20.0
  hypember:
    policy_delay: 1     # actors and entropy coefficients every update (Algorithm 1, the authors' code)
    target_delay: 2     # the target critics' soft update every 2nd update (the paper's "target delay")
    ensemble_size: 5
    actor: {type: hyper, trunk: [256, 512, 1024], blocks: 2, generated: [256]}
    critic: {type: hyper, trunk: [256, 512, 1024], blocks: 2, generated: [256]}
    critic_loss: huber
    actor_lr: 1.0e-6
    critic_lr: 5.0e-6
    obs_squash: null    # a scale may set it per environment ({gyre: 3.0}): the hypernetworks' inputs
    alpha_lr: 1.0e-4
    init_alpha: 0.1
    log_std_bounds: [-10.0, 2.0]
    ucb_eta: 5.0
    bellman_temperature: 20.0

# Reference controllers, evaluated by the sweeps and fixed cases beside the agents (no training):
# settings per environment (hypember/controllers.py says what each law does).
references:
  zero: {}
  classical:
    ks: {gain: 16.0}    # a = clip(-gain * sensors): the best of studies/tune_classical.py's grid
    gyre: {}            # head for the observed target at full speed

robustness:
  scenarios: [measurement, misspecification, combined]
  levels: [0.0, 0.05, 0.1, 0.2, 0.3, 0.4]
  episodes: 20          # per trained seed and level; the same episodes everywhere
  seed: 12345           # evaluation episodes (common random numbers)
  lambdas: [0.0, 0.25, 0.5, 1.0]   # UA selection argmax(Q_mean - lambda Q_std), ensembles only
  headline_lambda: 0.25

cases:
  ks:
    algos: [hypember, sunrise, hyperl]
    reset: {seed: 2024, mu: 0.175}
    # condition: [measurement level, misspecification level]
    conditions: {ideal: [0.0, 0.0], measurement: [0.2, 0.0], misspecification: [0.0, 0.3], combined: [0.2, 0.3]}
    q_levels: [0.0, 0.2]
    noise_seed: 7
  gyre:
    algos: [hypember, sunrise, hyperl]
    reset: {seed: 2024, mu: [0.19, 0.85], start: [0.55, 0.51], target: [1.09, 0.13]}
    conditions: {ideal: [0.0, 0.0], measurement: [0.4, 0.0], misspecification: [0.0, 0.4], combined: [0.4, 0.4]}
    q_levels: [0.0, 0.2, 0.4]
    q_grid: 41            # points per unit length of the Q map over the domain
    noise_seed: 7

# How the tables summarise results (a change here reruns only the figure jobs that use it).
report:
  training_reward_last: 0.1   # training reward (Tables 1, 3): mean of a seed's last 10 % of episodes
  training_curve_window: 20   # the training-episodes panel: each seed's running mean over 20 episodes
  # the project's goal for an agent that controls (REPRODUCTION.md; reproduction.py judges it)
  goal: {within_classical: 2.0, min_success: 0.9}

# A scale deep-merges into everything above; only existing keys may be overridden.
scales:
  paper: {}
  quick:
    # The hour's preview. Every override and its measurement: docs/pipeline.md#what-each-scale-overrides.
    # Shorter training episodes (evaluation keeps the full ones): more draws of mu for the same updates.
    envs:
      ks: {kwargs: {max_steps: 250}}
      gyre: {kwargs: {max_steps: 200}}
    training:
      seeds: [0, 1, 2]
      episodes: {ks: 200, gyre: 120}
      warmup_episodes: 5
      updates_per_episode: {ks: 25, gyre: 100}
      eval_every: {ks: 25, gyre: 20}
    algorithms:
      # Exploration N(0, 0.3) and entropy lr 1e-3: what learns KS in 5,000 updates (paper 0.1, 1e-4).
      # Ensembles of 3 updating their actors every 2nd update: the hour's compute (paper 5, every update).
      td3: {explore_noise: 0.3}
      polyl0_td3: {explore_noise: 0.3}
      sunrise: {actor: {hidden: [256, 256]}, critic: {hidden: [256, 256]}, actor_lr: 3.0e-4, critic_lr: 3.0e-4,
                policy_delay: 2, alpha_lr: 1.0e-3, ensemble_size: 3}
      hypember: {actor: {trunk: [128], blocks: 0, generated: [64]}, critic: {trunk: [128], blocks: 0, generated: [64]},
                 actor_lr: 1.0e-4, critic_lr: 3.0e-4, policy_delay: 2, alpha_lr: 1.0e-3, ensemble_size: 3}
      hyperl: {actor: {trunk: [128], blocks: 0, generated: [64]}, critic: {trunk: [128], blocks: 0, generated: [64]},
               actor_lr: 1.0e-4, critic_lr: 3.0e-4, explore_noise: 0.3}
    robustness: {episodes: 10}
  long:
    # The reproduction: the paper's seeds, members and sweep episodes; quick's KS episodes x3, the
    # gyre at the budget where the agents become competent; about 10 h on 2 cores, run in parts.
    # obs_squash and HypEMBER's critic lr 1e-4 (the authors' code): keep the hypernetwork critics
    # from diverging on the gyre (docs/studies.md#obs_squash).
    base: quick
    training:
      seeds: [0, 1, 2, 3, 4]
      episodes: {ks: 600, gyre: 925}
      eval_every: {ks: 75, gyre: 154}
    algorithms:
      sunrise: {ensemble_size: 5}
      hypember: {ensemble_size: 5, critic_lr: 1.0e-4, obs_squash: {gyre: 3.0}}
      hyperl: {obs_squash: {gyre: 3.0}}
    robustness: {episodes: 20}
  wide:
    # The width step: long on KS with about 4x the parameters and the ensembles' paper schedule, on
    # long's evaluation episodes (docs/studies.md#the-width-step-on-ks); no residual blocks (their cost).
    base: long
    subset: {envs: [ks], algorithms: [sunrise, hypember, hyperl]}
    algorithms:
      sunrise: {actor: {hidden: [512, 512]}, critic: {hidden: [512, 512]}, policy_delay: 1, alpha_lr: 1.0e-4}
      hypember: {actor: {trunk: [256], generated: [128]}, critic: {trunk: [256], generated: [128]},
                 policy_delay: 1, alpha_lr: 1.0e-4}
      hyperl: {actor: {trunk: [256], generated: [128]}, critic: {trunk: [256], generated: [128]}}
  explore:
    # The TD3 family at long's widths with the paper's exploration noise N(0, 0.1), on long's KS episodes.
    base: long
    subset: {envs: [ks], algorithms: [td3, polyl0_td3, hyperl]}
    algorithms:
      td3: {explore_noise: 0.1}
      polyl0_td3: {explore_noise: 0.1}
      hyperl: {explore_noise: 0.1}
  smoke:
    envs:
      ks: {kwargs: {max_steps: 60, burn_in: 20.0}, eval_kwargs: {max_steps: 60}}
      gyre: {kwargs: {max_steps: 60}, eval_kwargs: {max_steps: 60}}
    training:
      seeds: [0]
      episodes: {ks: 3, gyre: 3}
      warmup_episodes: 1
      updates_per_episode: {ks: 4, gyre: 4}
      batch_size: 32
      replay_size: 10000
      checkpoint_every: 1
      log_every: 1
      eval_every: {ks: 1, gyre: 1}
      eval_episodes: 2
    algorithms:
      td3: {actor: {hidden: [32, 32]}, critic: {hidden: [32, 32]}}
      hyperl: {actor: {trunk: [32], blocks: 0, generated: [16]}, critic: {trunk: [32], blocks: 0, generated: [16]}}
      polyl0_td3: {critic: {hidden: [32, 32]}}
      sunrise: {ensemble_size: 3, actor: {hidden: [32, 32]}, critic: {hidden: [32, 32]}}
      hypember: {ensemble_size: 3, actor: {trunk: [32], blocks: 0, generated: [16]}, critic: {trunk: [32], blocks: 0, generated: [16]}}
    robustness: {scenarios: [measurement, combined], levels: [0.0, 0.2, 0.4], episodes: 2, lambdas: [0.0, 0.25]}
    cases:
      gyre: {q_grid: 5}
