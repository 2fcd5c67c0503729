"""Where the trained gyre agents lose their return (not in CI, seconds on one core).

    python studies/gyre_failures.py [--scale quick] [--algos hyperl,td3] [--seeds 0,1,2]

Rolls out each trained agent of a scale (results/<scale>/train/gyre/<algo>/seed<k>.pt, the
deterministic `mean` selection), the classical controller and zero action on the training
evaluation's pinned full-length episodes, and prints per policy:
- the return, split into its distance part (the sum of d^2) and its action part (the sum of
  0.4 |a|^2), both means over all episodes, and the success rate;
- for the failed episodes (those that never reach the target, so run all 801 steps), over their
  last 100 steps: the distance to the target (mean and std within the episode: a small std is
  hovering, not circling) and the mean |a| (1 is full speed along an axis, sqrt 2 the box's corner);
  the true flow's mean speed there, and the mean velocity towards the target of the flow and of the
  control (max_speed a): a control that only cancels the flow's push away holds the particle;
- for an agent, in those hovering states: the mean over its critics (TD3's twins, an ensemble's N)
  of Q(s, pi(s)), what hovering forever would cost (the mean per-step cost there over 1 - gamma:
  discounted, not the rest of the episode), and the share of states where the critics prefer
  classical control's action (full speed straight at the target) to the policy's.
Writes studies/results/gyre_failures_<scale>.md.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
TAIL = 100


def rollout(venv, options, policy):
    """Every pinned episode to its end: (distance part, action part, success, per-step distance
    (step, episode), per-step |a|, per-step cost, per-step observation, per-step flow speed, flow
    and control velocity towards the target), live steps only."""
    from hypember.envs.gyre import velocity

    obs, _ = venv.reset(seed=0, options=options)
    n = obs.shape[0]
    live, success, ret = np.ones(n, bool), np.zeros(n, bool), np.zeros(n)
    steps = []
    while live.any():
        a = np.clip(policy(obs), -1.0, 1.0)
        d2 = np.sum(obs[:, :2].astype(float) ** 2, axis=1)  # obs = [dx, dy, zeta, beta, omega]
        act = venv.action_cost * np.sum(a**2, axis=1)
        vx, vy = velocity(*venv._pos.T, venv._steps * venv.dt, *venv.mu.T, venv.A)  # the true flow
        towards = obs[:, :2] / np.maximum(np.sqrt(d2), 1e-12)[:, None]
        flow_in = vx * towards[:, 0] + vy * towards[:, 1]
        control_in = venv.max_speed * np.sum(a * towards, axis=1)
        steps.append((live.copy(), d2, act, np.sqrt(np.sum(a**2, axis=1)), obs.copy(), np.hypot(vx, vy),
                      flow_in, control_in))
        obs, reward, terminated, truncated, _ = venv.step(a)
        ret += reward  # a finished episode's reward is 0
        success |= live & terminated
        live &= ~(terminated | truncated)
    alive, d2, act, speed, states, flow, flow_in, control_in = (np.array(x) for x in zip(*steps))
    dist_part, act_part = (alive * d2).sum(0), (alive * act).sum(0)
    assert np.allclose(dist_part + act_part, -ret, rtol=1e-4), "the parts must add up to the return"
    return dist_part, act_part, success, np.sqrt(d2), speed, d2 + act, states, (flow, flow_in, control_in)


def row(name, agent, policy, classical, venv, options) -> str:
    dist_part, act_part, success, dist, speed, cost, states, flows = rollout(venv, options, policy)
    failed = ~success  # these ran every step, so the last TAIL rows are theirs
    cells = [name, f"{-(dist_part + act_part).mean():.1f}", f"{-dist_part.mean():.1f}",
             f"{-act_part.mean():.1f}", f"{success.mean():.1f}"]
    if not failed.any():
        return "| " + " | ".join(cells + ["-"] * 7) + " |"
    d, s = dist[-TAIL:, failed], speed[-TAIL:, failed]
    flow, flow_in, control_in = (f[-TAIL:, failed] for f in flows)
    cells += [" ".join(f"{m:.2f}±{v:.2f}" for m, v in zip(d.mean(0), d.std(0))),
              " ".join(f"{m:.2f}" for m in s.mean(0)), " ".join(f"{m:.2f}" for m in flow.mean(0)),
              " ".join(f"{f:+.2f}/{c:+.2f}" for f, c in zip(flow_in.mean(0), control_in.mean(0)))]
    if agent is None:
        return "| " + " | ".join(cells + ["-"] * 3) + " |"
    hovering = states[-TAIL:, failed].reshape(-1, states.shape[-1])
    q_policy = agent.q_values(hovering, policy(hovering)).mean(0)
    q_classical = agent.q_values(hovering, classical(hovering)).mean(0)
    forever = -cost[-TAIL:, failed].mean() / (1 - agent.hparams["gamma"])
    cells += [f"{q_policy.mean():.1f}", f"{forever:.1f}", f"{np.mean(q_classical > q_policy):.0%}"]
    return "| " + " | ".join(cells) + " |"


def main() -> None:
    from hypember import agents, controllers, evaluate
    from hypember import config as hc
    from hypember.envs import make_vec

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", default="quick")
    ap.add_argument("--algos", default="hyperl,td3")
    ap.add_argument("--seeds", default="0,1,2")
    args = ap.parse_args()
    os.chdir(ROOT)
    import torch

    torch.set_num_threads(1)
    job = hc.train_job(hc.load(scale=args.scale), "gyre", args.algos.split(",")[0], 0)
    episodes = job["eval_episodes"]
    options, kwargs = evaluate.episode_options("gyre", job["eval_env_kwargs"], episodes=episodes,
                                               seed=job["eval_seed"])
    venv = make_vec("gyre", episodes, **kwargs)
    obs_space, act_space = venv.single_observation_space, venv.single_action_space
    classical = controllers.make("classical", "gyre", act_space).act
    lines = [f"Gyre, scale `{args.scale}`, the training evaluation's {episodes} pinned full-length episodes "
             f"(`python studies/gyre_failures.py --scale {args.scale} --algos {args.algos} --seeds "
             f"{args.seeds}`). Return and its parts: means over all episodes. Failed: the episodes that "
             f"never reach the target, one entry each, over their last {TAIL} steps (distance: mean±std "
             "within the episode). Q: mean over the critics in those states; hovering forever: the "
             "discounted cost of staying there; classical preferred: the share of those states where "
             "the critics rate full speed straight at the target above the policy's action. Flow: the "
             "true flow's speed; towards: the mean velocity towards the target of the flow / of the "
             f"control (max speed {venv.max_speed}).", "",
             "| policy | return | distance part | action part | success | failed: distance to target | "
             "failed: mean abs(a) | failed: flow speed | failed: towards target, flow/control | "
             "failed: Q(s, pi(s)) | failed: hovering forever | classical preferred |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    lines.append(row("classical", None, classical, classical, venv, options))
    lines.append(row("zero", None, lambda o: np.zeros((o.shape[0], 2)), classical, venv, options))
    for algo in args.algos.split(","):
        for seed in map(int, args.seeds.split(",")):
            agent = agents.load(f"results/{args.scale}/train/gyre/{algo}/seed{seed}.pt", obs_space, act_space)
            lines.append(row(f"{algo} seed {seed}", agent, lambda o, agent=agent: agent.act(o, mode="mean"),
                             classical, venv, options))
    text = "\n".join(lines) + "\n"
    print(text)
    (ROOT / "studies" / "results" / f"gyre_failures_{args.scale}.md").write_text(text)


if __name__ == "__main__":
    main()
