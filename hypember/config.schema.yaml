# JSON Schema of config.yaml, checked (for the base config and for the resolved scale) before any job.
# The one source of every limit: the agents check their hyperparameters against `agent`, the
# networks their specs against `net` (hypember/schema.py).
$schema: "https://json-schema.org/draft/2020-12/schema"
title: hypember experiment configuration
type: object
additionalProperties: false
required: [scale, subset, plugins, runtime, envs, training, agent_defaults, algorithms, references, robustness, cases, report, scales]

$defs:
  pos: {type: number, exclusiveMinimum: 0}
  nonneg: {type: number, minimum: 0}
  posint: {type: integer, minimum: 1}
  lr: {type: number, exclusiveMinimum: 0, maximum: 1}
  absent: {not: {}}   # a key the chosen branch does not take (hypember/schema.py names it so)
  range: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  level: {type: number, minimum: 0, maximum: 1}
  widths: {type: array, items: {$ref: "#/$defs/posint"}, minItems: 1}
  widths0: {type: array, items: {$ref: "#/$defs/posint"}}   # may be empty: no hidden layer
  env:
    type: object
    additionalProperties: false
    required: [class, kwargs, eval_kwargs]
    properties:
      class: {type: string, pattern: "^[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_]*$"}   # module:Class, an BatchedEnv
      kwargs: {type: object}       # checked by the environment's constructor
      eval_kwargs: {type: object}
  name: {type: string, pattern: "^[a-z][a-z0-9_]*$"}   # a wildcard and a file name
  per_env_count: {type: object, propertyNames: {$ref: "#/$defs/name"}, additionalProperties: {$ref: "#/$defs/posint"}}
  # an agent's name is a wildcard and a file name; which names exist, hypember.agents.AGENTS says
  algo_name: {type: string, pattern: "^[a-z][a-z0-9_]*$"}
  device: {enum: [auto, cpu, cuda]}
  precision: {enum: [fp32, bf16]}
  compile: {type: boolean}
  obs_squash:  # null: the networks see the raw observation; c > 0: c tanh(o / c), bounded by c
    oneOf:
      - {$ref: "#/$defs/obs_squash_value"}
      - {type: object, propertyNames: {$ref: "#/$defs/name"}, additionalProperties: {$ref: "#/$defs/obs_squash_value"}}
  obs_squash_value: {type: [number, "null"], exclusiveMinimum: 0}
  runtime_choices:  # the runtime keys an agent takes from config.yaml's runtime as they are
    type: object
    properties: {device: {$ref: "#/$defs/device"}, precision: {$ref: "#/$defs/precision"},
                 compile: {$ref: "#/$defs/compile"}}
  net:
    # one branch per type (if/then, not oneOf: an error then names the key inside the chosen type)
    type: object
    required: [type]
    properties: {type: {enum: [mlp, hyper, poly]}}
    allOf:
      - if: {required: [type], properties: {type: {const: mlp}}}
        then:
          properties: {type: true, hidden: {$ref: "#/$defs/widths0"}}
          required: [hidden]
          additionalProperties: false
      - if: {required: [type], properties: {type: {const: hyper}}}
        then:
          properties:
            type: true
            trunk: {$ref: "#/$defs/widths"}
            blocks: {type: integer, minimum: 0}
            generated: {$ref: "#/$defs/widths0"}
          required: [trunk, blocks, generated]
          additionalProperties: false
      - if: {required: [type], properties: {type: {const: poly}}}
        then:
          properties:
            type: true
            degree: {type: integer, minimum: 1, maximum: 3}
            drop_rate: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
            temperature: {$ref: "#/$defs/pos"}
            stretch:   # the hard-concrete gate's stretch (lo, hi), around [0, 1]
              type: array
              prefixItems: [{type: number, exclusiveMaximum: 0}, {type: number, exclusiveMinimum: 1}]
              minItems: 2
              maxItems: 2
            l0_weight_decay: {$ref: "#/$defs/nonneg"}
            l0_penalty: {$ref: "#/$defs/nonneg"}
            adamw_weight_decay: {$ref: "#/$defs/nonneg"}   # the poly actor's AdamW decoupled decay
          required: [degree, drop_rate, temperature, stretch, l0_weight_decay, l0_penalty, adamw_weight_decay]
          additionalProperties: false
  algorithm:
    type: object
    required: [family, actor, critic, critic_loss, actor_lr, critic_lr]
    properties:
      family: {enum: [td3, sunrise]}
      actor: {$ref: "#/$defs/net"}
      critic: {$ref: "#/$defs/net"}
      critic_loss: {enum: [mse, huber]}
      actor_lr: {$ref: "#/$defs/lr"}
      critic_lr: {$ref: "#/$defs/lr"}
      gamma: {type: number, minimum: 0, maximum: 1}
      tau: {type: number, exclusiveMinimum: 0, maximum: 1}
      policy_delay: {$ref: "#/$defs/posint"}   # the actor's delay (sunrise family: and the entropy coefficients')
      target_delay: {$ref: "#/$defs/posint"}   # sunrise family: the target critics' soft-update delay
      explore_noise: {$ref: "#/$defs/nonneg"}
      target_noise: {$ref: "#/$defs/nonneg"}
      noise_clip: {$ref: "#/$defs/nonneg"}
      ensemble_size: {type: integer, minimum: 2}
      alpha_lr: {type: number, minimum: 0, maximum: 1}   # 0: a fixed entropy coefficient
      init_alpha: {$ref: "#/$defs/pos"}
      log_std_bounds: {$ref: "#/$defs/range"}
      ucb_eta: {$ref: "#/$defs/nonneg"}
      bellman_temperature: {$ref: "#/$defs/nonneg"}     # 0: unweighted backups
      obs_squash: {$ref: "#/$defs/obs_squash"}
    additionalProperties: false
    if: {properties: {family: {const: td3}}}
    then:  # TD3: the targets follow the actor (policy_delay); no ensemble keys
      required: [explore_noise, target_noise, noise_clip]
      properties:
        target_delay: {$ref: "#/$defs/absent"}
        ensemble_size: {$ref: "#/$defs/absent"}
        alpha_lr: {$ref: "#/$defs/absent"}
        init_alpha: {$ref: "#/$defs/absent"}
        log_std_bounds: {$ref: "#/$defs/absent"}
        ucb_eta: {$ref: "#/$defs/absent"}
        bellman_temperature: {$ref: "#/$defs/absent"}
    else:  # the sunrise family: no TD3 exploration noise or target smoothing, which it would ignore
      required: [policy_delay, target_delay, ensemble_size, alpha_lr, init_alpha, log_std_bounds, ucb_eta, bellman_temperature]
      properties: {explore_noise: {$ref: "#/$defs/absent"}, target_noise: {$ref: "#/$defs/absent"},
                   noise_clip: {$ref: "#/$defs/absent"}}
  agent:  # what an agent is built from: agent_defaults merged with its algorithms entry
    allOf:
      - {$ref: "#/$defs/algorithm"}
      - {required: [gamma, tau, policy_delay, obs_squash]}
  case:
    type: object
    additionalProperties: false
    required: [algos, reset, conditions, q_levels, noise_seed]
    properties:
      algos: {type: array, items: {$ref: "#/$defs/algo_name"}, minItems: 1, uniqueItems: true}
      reset: {type: object, required: [seed], properties: {seed: {type: integer, minimum: 0}}}
      conditions:
        type: object
        minProperties: 1
        additionalProperties:
          type: array
          items: {$ref: "#/$defs/level"}
          minItems: 2
          maxItems: 2
      q_levels: {type: array, items: {$ref: "#/$defs/level"}, minItems: 1}
      q_grid: {type: integer, minimum: 2}
      noise_seed: {type: integer, minimum: 0}

properties:
  scale: {type: string}
  plugins: {type: array, items: {type: string, pattern: "^[A-Za-z_][A-Za-z0-9_.]*$"}}   # modules registering agents
  subset:   # what a run trains and evaluates: null for all of envs / algorithms, else the names
    type: object
    additionalProperties: false
    required: [envs, algorithms]
    properties:
      envs: {oneOf: [{type: "null"}, {type: array, items: {$ref: "#/$defs/name"}, minItems: 1, uniqueItems: true}]}
      algorithms: {oneOf: [{type: "null"}, {type: array, items: {$ref: "#/$defs/algo_name"}, minItems: 1, uniqueItems: true}]}
  runtime:
    type: object
    additionalProperties: false
    required: [device, precision, threads, compile]
    properties:
      device: {$ref: "#/$defs/device"}
      precision: {$ref: "#/$defs/precision"}
      threads: {$ref: "#/$defs/posint"}
      compile: {$ref: "#/$defs/compile"}
  envs:   # one entry per environment (every per-environment map below has the same keys)
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties: {$ref: "#/$defs/env"}
  training:
    type: object
    additionalProperties: false
    required: [seeds, episodes, warmup_episodes, updates_per_episode, batch_size, replay_size, checkpoint_every, log_every,
               eval_every, eval_episodes, eval_seed]
    properties:
      seeds: {type: array, items: {type: integer, minimum: 0}, minItems: 1, uniqueItems: true}
      episodes: {$ref: "#/$defs/per_env_count"}
      warmup_episodes: {type: integer, minimum: 0}
      updates_per_episode:
        type: object
        propertyNames: {$ref: "#/$defs/name"}
        additionalProperties: {type: integer, minimum: 0}
      batch_size: {$ref: "#/$defs/posint"}
      replay_size: {$ref: "#/$defs/posint"}
      checkpoint_every: {$ref: "#/$defs/posint"}
      log_every: {$ref: "#/$defs/posint"}
      eval_every: {$ref: "#/$defs/per_env_count"}
      eval_episodes: {$ref: "#/$defs/posint"}
      eval_seed: {type: integer, minimum: 0}
  agent_defaults:
    type: object
    additionalProperties: false
    required: [gamma, tau, policy_delay, obs_squash]
    properties:
      gamma: {type: number, minimum: 0, maximum: 1}
      tau: {type: number, exclusiveMinimum: 0, maximum: 1}
      policy_delay: {$ref: "#/$defs/posint"}
      obs_squash: {$ref: "#/$defs/obs_squash"}
  algorithms:
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/algo_name"}
    additionalProperties: {$ref: "#/$defs/algorithm"}
  references:
    type: object
    additionalProperties: false
    properties:
      zero: {type: object, additionalProperties: {const: {}}}
      classical:   # per environment: the settings its class's classical() takes (its classical_settings)
        type: object
        additionalProperties: {type: object, additionalProperties: {$ref: "#/$defs/nonneg"}}
  robustness:
    type: object
    additionalProperties: false
    required: [scenarios, levels, episodes, seed, lambdas, headline_lambda]
    properties:
      scenarios:
        type: array
        items: {enum: [measurement, misspecification, combined]}
        minItems: 1
        uniqueItems: true
      levels: {type: array, items: {$ref: "#/$defs/level"}, minItems: 1, uniqueItems: true}
      episodes: {$ref: "#/$defs/posint"}
      seed: {type: integer, minimum: 0}
      lambdas: {type: array, items: {$ref: "#/$defs/nonneg"}, minItems: 1, uniqueItems: true}
      headline_lambda: {$ref: "#/$defs/nonneg"}
  cases:   # per environment (optional): its class's case_reset_keys say what reset must pin
    type: object
    propertyNames: {$ref: "#/$defs/name"}
    additionalProperties: {$ref: "#/$defs/case"}
  report:
    type: object
    additionalProperties: false
    required: [training_reward_last, training_curve_window, goal]
    properties:
      training_reward_last: {type: number, exclusiveMinimum: 0, maximum: 1}
      training_curve_window: {type: integer, minimum: 1}
      goal:
        type: object
        additionalProperties: false
        required: [within_classical, min_success]
        properties:
          within_classical: {type: number, minimum: 1}
          min_success: {type: number, minimum: 0, maximum: 1}
  scales:
    type: object
    minProperties: 1
    additionalProperties: {type: object}
