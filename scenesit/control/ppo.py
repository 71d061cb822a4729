"""PPO for the subtask controllers, one loop that reads top to bottom (after CleanRL's ppo_continuous_action).

Rollout of ``n_steps`` control steps on ``n_envs`` worlds, GAE, ``epochs`` passes of ``minibatches``
over the batch with the clipped objective and a value loss, gradient clipping; observation
normalisation (statistics updated after each iteration's update, so a rollout and its update see the
same normaliser). A truncated episode (time limit) bootstraps from the value of its last observation.

A run folder holds ``config.json``, ``checkpoint.pt`` (every ``checkpoint_minutes`` and at the end;
``--resume`` continues from it), ``policy.pt`` (the latest weights), ``log.csv`` (one row per
iteration) and ``curve.png`` (return and success over samples). With an ``evaluate`` function, each
checkpoint is also scored on seeded trials (``evals.csv``) and the best-scoring weights kept as
``best.pt``: PPO with a fixed small standard deviation drifts, and a later checkpoint is not always
a better one (a continued sit run fell from 79 % to 74 % success between 4M and 8M samples).
"""
from __future__ import annotations

import csv
import json
import time
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from scenesit.control.policy import ActorCritic, load_net, save_net
from scenesit.control.tasks import TASKS
from scenesit.control.vec_env import VecEnv


@dataclass
class Args:
    """Training settings (``scenesit train`` fills them from its flags)."""

    task: str = "walk"
    """Subtask: walk, left-turn, right-turn, sit; or meta (``task_overrides={"zones": [1, 2], "chairs": 12,
    "chair_seed": 0}``: spawn zones and the procedural chairs it trains on; ``"plan": False`` for the paper's
    57-d state, ``"policies": {"sit": "sit-meta-goal"}`` for shipped policies that stand in for the subtasks'
    own, ``"bump_penalty": 0.5`` for ``meta.MetaEnv``'s)."""
    out: str = "training/walk"
    """Run folder."""
    samples: int = 2_000_000
    """Train until this many environment samples (control steps over all worlds) in total."""
    resume: bool = False
    """Continue from ``out/checkpoint.pt``."""
    init_from: str | None = None
    """Start from these weights (a ``policy.pt``): the fine-tuning stages."""
    task_overrides: dict = field(default_factory=dict)
    """``TaskConfig`` fields to replace (``extra`` merged): e.g. {"extra": {"stage": 2}}, {"start_bank": path}."""
    n_envs: int = 64
    n_steps: int = 64
    """Control steps per world per iteration (batch = n_envs * n_steps)."""
    epochs: int = 5
    minibatches: int = 4
    lr: float = 3e-4
    gamma: float = 0.97
    lam: float = 0.95
    clip: float = 0.2
    vf_coef: float = 0.5
    max_grad_norm: float = 1.0
    target_kl: float = 0.02
    """Stop an iteration's epochs once the mean approximate KL of an epoch exceeds this."""
    hidden: tuple[int, ...] = (256, 256)
    action_std: float = 0.05
    """Standard deviation of the Gaussian (initial, if learned), radians of PD-target residual."""
    learn_std: bool = False
    """Learn a state-independent log standard deviation (the paper keeps it fixed)."""
    critic_warmup: int = 0
    """Iterations at the run's start (counted over resumes) that fit the value function only, the
    policy held: a fine-tuning run on new starts or a new reward term begins with a critic that
    misjudges them, and its first advantages would push the policy off what it already does well."""
    threads: int = 1
    """Physics stepping threads."""
    torch_threads: int = 1
    seed: int = 0
    checkpoint_minutes: float = 10.0


def _task_config(args: Args):
    cls = TASKS[args.task]
    base = cls.default_config()
    overrides = dict(args.task_overrides)
    if "extra" in overrides:
        overrides["extra"] = {**base.extra, **overrides["extra"]}
    return cls.with_overrides(**overrides)


def _make_env_and_net(args: Args):
    """The environment and a fresh network of ``args.task`` (a subtask, or "meta" over shipped subtasks)."""
    if args.task == "meta":
        from scenesit.control.meta import SUBTASKS, MetaEnv
        from scenesit.control.policy import HybridActorCritic, load_policy
        from scenesit.control.worlds import procedural_chair_worlds
        worlds = procedural_chair_worlds(int(args.task_overrides.get("chairs", 12)),
                                         seed=int(args.task_overrides.get("chair_seed", 0)))
        policies = {k: load_policy(v).net for k, v in args.task_overrides.get("policies", {}).items()}
        env = MetaEnv(args.n_envs, zones=tuple(args.task_overrides.get("zones", (1,))), worlds=worlds,
                      policies=policies or None, threads=args.threads, seed=args.seed,
                      plan=bool(args.task_overrides.get("plan", True)),
                      bump_penalty=float(args.task_overrides.get("bump_penalty", 0.0)))
        return env, HybridActorCritic(env.obs_size, len(SUBTASKS), args.hidden, args.action_std, args.learn_std)
    env = VecEnv(TASKS[args.task], args.n_envs, config=_task_config(args), threads=args.threads, seed=args.seed)
    return env, ActorCritic(env.obs_size, env.act_size, args.hidden, args.action_std, args.learn_std)


def _write_curve(log_path: Path, png_path: Path, title: str) -> None:
    """Plot return and success over samples from the CSV log."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from scenesit.atomic import atomic_path
    with open(log_path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return
    x = np.array([float(r["samples"]) for r in rows]) / 1e6
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    ax.plot(x, [float(r["return_mean"]) for r in rows], color="tab:blue", label="episode return")
    ax.set_xlabel("samples (millions)")
    ax.set_ylabel("mean episode return", color="tab:blue")
    ax2 = ax.twinx()
    ax2.plot(x, [float(r["success_rate"]) for r in rows], color="tab:green", label="success")
    ax2.set_ylim(0, 1.02)
    ax2.set_ylabel("success rate (recent episodes)", color="tab:green")
    ax.set_title(title)
    fig.tight_layout()
    with atomic_path(png_path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)


def _save_checkpoint(path: Path, net, opt, state: dict) -> None:
    from scenesit.atomic import atomic_path
    with atomic_path(path) as tmp:
        torch.save({"net": net.state_dict(), "opt": opt.state_dict(), **state}, tmp)


def train(args: Args, *, progress: bool = True, evaluate: Callable[[ActorCritic], float] | None = None) -> Path:
    """Train ``args.task`` with PPO until ``args.samples``; returns the run folder.

    Every ``checkpoint_minutes`` the checkpoint, policy, log and curve are rewritten, so a run can be
    stopped at any moment and resumed. ``evaluate(net)`` (higher is better), when given, scores each
    checkpoint; the best weights so far are ``best.pt``.
    """
    torch.set_num_threads(args.torch_threads)
    torch.manual_seed(args.seed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ckpt_path, log_path = out / "checkpoint.pt", out / "log.csv"
    env, net = _make_env_and_net(args)
    if args.init_from:
        start = load_net(args.init_from)
        if getattr(start, "n_choices", 0) and start.n_choices < net.n_choices:  # a meta net from before a new subtask
            net.load_fewer_choices(start)
        elif start.obs_size < net.obs_size:  # a subtask net from before its goal feature (``tasks.turn``)
            net.load_fewer_inputs(start)
        else:
            net.load_state_dict(start.state_dict())
        with torch.no_grad():  # a fine-tuning run starts from its own action_std (learned or fixed)
            net.log_std.fill_(float(np.log(args.action_std)))
    opt = torch.optim.Adam(net.parameters(), lr=args.lr, eps=1e-5)
    samples, iteration, wall_before, best_score = 0, 0, 0.0, -np.inf
    if args.resume and ckpt_path.is_file():
        ck = torch.load(ckpt_path, map_location="cpu", weights_only=False)
        net.load_state_dict(ck["net"])
        opt.load_state_dict(ck["opt"])
        for group in opt.param_groups:  # the saved state carries its own rate: this run's wins
            group["lr"] = args.lr
        samples, iteration, wall_before = ck["samples"], ck["iteration"], ck["wall_s"]
        best_score = ck.get("best_score", -np.inf)
        env.rng = np.random.default_rng([args.seed, iteration])
    (out / "config.json").write_text(json.dumps(asdict(args), indent=1, default=str) + "\n")
    if evaluate is not None and not (out / "best.pt").is_file():  # the starting weights are a candidate too
        best_score = _score_checkpoint(out, net, args, samples, wall_before, evaluate, best_score)

    n, T, d, a_size = args.n_envs, args.n_steps, env.obs_size, env.act_size
    obs_buf = torch.zeros(T, n, d)
    act_buf = torch.zeros(T, n, a_size)
    logp_buf, rew_buf, done_buf, val_buf = (torch.zeros(T, n) for _ in range(4))
    recent_ret, recent_len, recent_succ = deque(maxlen=200), deque(maxlen=200), deque(maxlen=200)
    term_sums: dict[str, float] = {}
    new_log = not log_path.is_file() or not args.resume
    log_file = open(log_path, "w" if new_log else "a", newline="")
    writer = None
    t_start = time.perf_counter()
    last_ckpt = t_start
    obs = torch.as_tensor(env.reset(), dtype=torch.float32)
    bar = _Progress(progress, args.samples, samples, args.task)
    try:
        while samples < args.samples:
            iteration += 1
            t_iter = time.perf_counter()
            term_sums.clear()
            # ---- rollout
            for t in range(T):
                with torch.no_grad():
                    dist = net.distribution(obs)
                    action = dist.sample()
                    logp_buf[t] = dist.log_prob(action)
                    val_buf[t] = net.value(obs)
                obs_buf[t], act_buf[t] = obs, action
                next_obs, reward, term, trunc, info = env.step(action.numpy())
                reward = reward.copy()
                if trunc.any():  # bootstrap the time limit from the last observation's value
                    ids = np.flatnonzero(trunc)
                    with torch.no_grad():
                        final = torch.as_tensor(info["final_obs"][ids], dtype=torch.float32)
                        reward[ids] += args.gamma * net.value(final).numpy()
                rew_buf[t] = torch.as_tensor(reward, dtype=torch.float32)
                done_buf[t] = torch.as_tensor(term | trunc, dtype=torch.float32)
                for k, v in info.items():
                    if k.startswith("reward/"):
                        term_sums[k] = term_sums.get(k, 0.0) + float(v.mean()) / T
                if "episode_return" in info:
                    recent_ret.extend(info["episode_return"].tolist())
                    recent_len.extend(info["episode_length"].tolist())
                    recent_succ.extend(info["episode_success"].astype(float).tolist())
                obs = torch.as_tensor(next_obs, dtype=torch.float32)
            samples += n * T
            t_rollout = time.perf_counter() - t_iter
            # ---- GAE
            with torch.no_grad():
                next_value = net.value(obs)
            adv = torch.zeros(T, n)
            last = torch.zeros(n)
            for t in reversed(range(T)):
                nv = next_value if t == T - 1 else val_buf[t + 1]
                nonterminal = 1.0 - done_buf[t]
                delta = rew_buf[t] + args.gamma * nv * nonterminal - val_buf[t]
                last = delta + args.gamma * args.lam * nonterminal * last
                adv[t] = last
            ret = adv + val_buf
            # ---- update
            b_obs, b_act = obs_buf.reshape(-1, d), act_buf.reshape(-1, a_size)
            b_logp, b_adv, b_ret = logp_buf.reshape(-1), adv.reshape(-1), ret.reshape(-1)
            batch, mb = n * T, (n * T) // args.minibatches
            clipfracs, kls = [], []
            warm = iteration > args.critic_warmup
            for _ in range(args.epochs):
                perm = torch.randperm(batch)
                for s in range(0, batch, mb):
                    idx = perm[s:s + mb]
                    dist = net.distribution(b_obs[idx])
                    logp = dist.log_prob(b_act[idx])
                    ratio = (logp - b_logp[idx]).exp()
                    a = b_adv[idx]
                    a = (a - a.mean()) / (a.std() + 1e-8)
                    pg_loss = torch.max(-a * ratio, -a * ratio.clamp(1 - args.clip, 1 + args.clip)).mean()
                    v_loss = 0.5 * ((net.value(b_obs[idx]) - b_ret[idx]) ** 2).mean()
                    loss = args.vf_coef * v_loss + (pg_loss if warm else 0.0)
                    opt.zero_grad()
                    loss.backward()
                    torch.nn.utils.clip_grad_norm_(net.parameters(), args.max_grad_norm)
                    opt.step()
                    with torch.no_grad():
                        kls.append(float(((ratio - 1) - (logp - b_logp[idx])).mean()))
                        clipfracs.append(float(((ratio - 1).abs() > args.clip).float().mean()))
                if np.mean(kls[-args.minibatches:]) > args.target_kl:
                    break  # the policy moved far enough for one batch
            net.norm.update(b_obs.numpy())
            # ---- log
            now = time.perf_counter()
            row = {"iteration": iteration, "samples": samples, "wall_s": round(wall_before + now - t_start, 1),
                   "samples_per_s": round(n * T / (now - t_iter)), "rollout_s": round(t_rollout, 2),
                   "return_mean": round(float(np.mean(recent_ret)), 4) if recent_ret else 0.0,
                   "episode_length": round(float(np.mean(recent_len)), 1) if recent_len else 0.0,
                   "success_rate": round(float(np.mean(recent_succ)), 4) if recent_succ else 0.0,
                   **{k: round(v, 5) for k, v in sorted(term_sums.items())},
                   "losses/policy": round(pg_loss.item(), 5), "losses/value": round(v_loss.item(), 5),
                   "losses/approx_kl": round(float(np.mean(kls)), 5), "losses/clipfrac": round(float(np.mean(clipfracs)), 4)}
            if writer is None:
                writer = csv.DictWriter(log_file, fieldnames=list(row))
                if new_log:
                    writer.writeheader()
            writer.writerow(row)
            log_file.flush()
            bar.update(samples, row)
            if now - last_ckpt > 60 * args.checkpoint_minutes or samples >= args.samples:
                if evaluate is not None:
                    best_score = _score_checkpoint(out, net, args, samples, row["wall_s"], evaluate, best_score)
                _finish_checkpoint(out, net, opt, args, samples, iteration, row["wall_s"], log_path,
                                   best_score)
                last_ckpt = time.perf_counter()
    finally:
        bar.close()
        log_file.close()
        env.close()
    return out


def _score_checkpoint(out: Path, net, args: Args, samples: int, wall_s: float,
                      evaluate: Callable[[ActorCritic], float], best_score: float) -> float:
    """Score the weights now, log it to ``evals.csv``, keep them as ``best.pt`` if best; the new best."""
    score = float(evaluate(net))
    path = out / "evals.csv"
    new = not path.is_file()
    with open(path, "a") as f:
        if new:
            f.write("samples,wall_s,score\n")
        f.write(f"{samples},{wall_s},{score:.4f}\n")
    if score > best_score:
        save_net(net, out / "best.pt", name=args.task, extra={"samples": samples, "wall_s": wall_s, "score": score})
        return score
    return best_score


def _finish_checkpoint(out: Path, net, opt, args: Args, samples: int, iteration: int, wall_s: float,
                       log_path: Path, best_score: float = -np.inf) -> None:
    _save_checkpoint(out / "checkpoint.pt", net, opt, {"samples": samples, "iteration": iteration, "wall_s": wall_s,
                                                       "best_score": best_score})
    save_net(net, out / "policy.pt", name=args.task, extra={"samples": samples, "wall_s": wall_s})
    _write_curve(log_path, out / "curve.png", f"{args.task}: PPO ({out.name})")


class _Progress:
    """A rich progress bar with samples/s and recent return; plain log lines when not on a terminal."""

    def __init__(self, enabled: bool, total: int, done: int, name: str) -> None:
        import sys
        self.tty = enabled and sys.stderr.isatty()
        self.enabled = enabled
        self._bar = None
        if self.tty:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
            self._bar = Progress(TextColumn(f"train {name}"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("{task.fields[info]}"), TimeRemainingColumn())
            self._bar.start()
            self._task = self._bar.add_task(name, total=total, completed=done, info="")

    def update(self, samples: int, row: dict) -> None:
        info = (f"{row['samples_per_s']} samples/s  return {row['return_mean']:.2f}  "
                f"success {row['success_rate']:.2f}  len {row['episode_length']:.0f}")
        if self._bar is not None:
            self._bar.update(self._task, completed=samples, info=info)
        elif self.enabled:
            print(f"iter {row['iteration']}  samples {samples}  {info}", flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()

