"""Behaviour cloning of the rule-timed chain into a meta network: where the learned meta controller starts.

Beyond the paper, which trains its meta controller from scratch with PPO: from scratch ours reached
8.5 % (Zone 1) in 200k decisions, far under the rule-timed chain (``evaluate.ScriptedMeta``), since a
random choice every 0.5 s (a turn cut short, a sit far from the seat) mostly falls. So the meta network
first learns to choose what the rules choose, and PPO then improves on that (``curriculum.META_STAGES``).
From the paper's 57-d state alone the rules could not be cloned (9.4 % Easy against their 22 %): they
act on what runs and how far through its clip it is, and on the planned path, which that state lacks;
the meta state's plan (``meta.plan_feature``) carries them.

Data (DAgger, Ross et al. 2011): round 0 runs the rules; each later round runs the network so far
(its likeliest choice and mean target) with probability ``1 - beta`` per decision, the rules
otherwise, and the rules label every decision, so the network also sees the states its own
mistakes lead to. The rules keep their own phase (walk, turn, sit) from what has run, so a label
can be stale after a long detour; ``beta`` keeps the rollouts near the rules' own.

Loss: the negative log-likelihood of the rules' action under the hybrid distribution (cross entropy
of the choice; for walk decisions the Gaussian target's, a squared error in metres over its fixed
spread). The critic is left as it is: PPO fits it first (``ppo.Args.critic_warmup``).
"""
from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np
import torch

from scenesit.control.policy import HybridActorCritic


def collect_decisions(n_decisions: int, *, controller: str = "scripted-nostop", zones: tuple[int, ...] = (1, 2, 3),
                      net: HybridActorCritic | None = None, beta: float = 1.0, seed: int = 0, n_envs: int = 64,
                      threads: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Decisions of the rule-timed ``controller`` from DESIGN.md spawns on the procedural training chairs.

    Args:
        n_decisions: how many to record.
        controller: a rule-timed ``evaluate.CONTROLLERS`` name (it labels every decision).
        zones: spawn zones.
        net: the learner; with ``beta`` < 1 it acts instead of the rules with probability ``1 - beta``.
        beta: the share of decisions the rules act on.
        seed: seeds the chairs (12, ``worlds.procedural_chair_worlds``), spawns and the mixing.

    Returns:
        obs (n_decisions, ``MetaEnv.obs_size``) and the rules' actions (n_decisions, 3) ``[k, x, y]``.
    """
    from scenesit.control.evaluate import _controller, drive_step
    from scenesit.control.meta import MetaEnv
    from scenesit.control.worlds import TRAIN_STYLES, procedural_chair_worlds
    if net is None and beta < 1.0:
        raise ValueError("beta < 1 needs a network to act")
    rng = np.random.default_rng([seed, 1])
    env = MetaEnv(n_envs, zones=zones, threads=threads, seed=seed,
                  worlds=procedural_chair_worlds(12, seed=seed, styles=TRAIN_STYLES))
    obs_rows, act_rows = [], []
    try:
        rules = _controller(controller, env)
        obs = env.reset()
        rules.start(np.arange(env.n))
        while len(obs_rows) * env.n < n_decisions:
            label = rules.act(obs)
            obs_rows.append(obs.copy())
            act_rows.append(label.copy())
            action = label
            if beta < 1.0:
                learner = rng.random(env.n) >= beta
                action = np.where(learner[:, None], net.act(obs), label)
            obs = drive_step(env, rules, action)[0]
    finally:
        env.close()
    return np.concatenate(obs_rows)[:n_decisions], np.concatenate(act_rows)[:n_decisions]


def fit(net: HybridActorCritic, obs: np.ndarray, actions: np.ndarray, *, epochs: int = 20, batch: int = 512,
        lr: float = 1e-3, seed: int = 0) -> list[float]:
    """Fit the actor (and the observation normaliser) to (obs (N, obs_size), actions (N, 3)) by maximum
    likelihood.

    Returns:
        The mean loss of each epoch (nats per decision).
    """
    gen = torch.Generator().manual_seed(seed)
    net.norm.update(obs)
    x = torch.as_tensor(obs, dtype=torch.float32)
    a = torch.as_tensor(actions, dtype=torch.float32)
    opt = torch.optim.Adam(net.actor.parameters(), lr=lr)
    losses = []
    for _ in range(epochs):
        perm = torch.randperm(len(x), generator=gen)
        total = 0.0
        for s in range(0, len(x), batch):
            idx = perm[s:s + batch]
            loss = -net.distribution(x[idx]).log_prob(a[idx]).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        losses.append(total / len(x))
    return losses


def clone_rules(out: str | Path, *, controller: str = "scripted-nostop", decisions: int = 20_000, rounds: int = 3,
                beta: float = 0.5, zones: tuple[int, ...] = (1, 2, 3), epochs: int = 20, seed: int = 0,
                threads: int = 1, n_envs: int = 64, hidden: tuple[int, ...] = (256, 256), action_std: float = 0.3,
                log=None) -> HybridActorCritic:
    """A meta network that imitates ``controller``: ``rounds`` of DAgger, ``decisions`` new labels each,
    the network refitted on all labels so far after each round. Writes ``out/log.csv`` (a row per round)
    and, at the end, ``out/policy.pt`` and ``out/checkpoint.pt`` as a PPO run would (``ppo``), so a PPO
    stage can start from it and ``curriculum.ship`` can ship it.

    Args:
        out: the run folder.
        log: ``print``-like or None.
    """
    from scenesit.control.meta import PAPER_SIZE, PLAN_SIZE, SUBTASKS
    from scenesit.control.policy import save_net
    from scenesit.atomic import atomic_path
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(seed)
    t0 = time.perf_counter()
    net = HybridActorCritic(PAPER_SIZE + PLAN_SIZE, len(SUBTASKS), hidden, action_std=action_std)
    obs_all, act_all, rows = [], [], []
    for r in range(rounds):
        obs, act = collect_decisions(decisions, controller=controller, zones=zones, net=net if r else None,
                                     beta=1.0 if r == 0 else beta, seed=seed * 100 + r, threads=threads,
                                     n_envs=n_envs)
        obs_all.append(obs)
        act_all.append(act)
        losses = fit(net, np.concatenate(obs_all), np.concatenate(act_all), epochs=epochs, seed=seed + r)
        agree = float(np.mean(net.act(obs)[:, 0] == act[:, 0]))
        rows.append({"round": r, "samples": sum(len(o) for o in obs_all), "wall_s": round(time.perf_counter() - t0, 1),
                     "loss_first": round(losses[0], 4), "loss_last": round(losses[-1], 4), "agreement": round(agree, 4)})
        if log is not None:
            log(f"clone round {r}: {rows[-1]['samples']} decisions, loss {losses[0]:.3f} -> {losses[-1]:.3f}, "
                f"choice agreement on this round's {agree:.3f}")
    with atomic_path(out / "log.csv") as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    done = {"samples": rows[-1]["samples"], "wall_s": rows[-1]["wall_s"]}
    save_net(net, out / "policy.pt", name="meta", extra=done)
    with atomic_path(out / "checkpoint.pt") as tmp:
        torch.save(done, tmp)
    return net
