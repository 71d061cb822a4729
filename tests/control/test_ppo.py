"""PPO on real environments with small budgets: one update lowers its loss, a short run learns, resume works."""
from __future__ import annotations

import csv

import numpy as np
import pytest
import torch

from scenesit.control.policy import ActorCritic, RunningNorm, load_net
from scenesit.control.ppo import Args, train


def test_running_norm_matches_numpy() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(3.0, 2.0, (100, 4)), rng.normal(-1.0, 0.5, (50, 4))
    norm = RunningNorm(4)
    norm.update(a)
    norm.update(b)
    both = np.concatenate([a, b])
    np.testing.assert_allclose(norm.mean.numpy(), both.mean(0), rtol=1e-5)  # 1e-4 prior count
    np.testing.assert_allclose(norm.var.numpy(), both.var(0), rtol=1e-4)


def test_clipped_objective_step_lowers_loss_on_a_fixed_batch() -> None:
    """One Adam step on the PPO surrogate of a fixed batch lowers that surrogate."""
    torch.manual_seed(0)
    net = ActorCritic(10, 3, (32, 32), action_std=0.2)
    obs = torch.randn(256, 10)
    with torch.no_grad():
        d = net.distribution(obs)
        act = d.sample()
        old_logp = d.log_prob(act)
    adv = torch.randn(256)

    def loss() -> torch.Tensor:
        ratio = (net.distribution(obs).log_prob(act) - old_logp).exp()
        return torch.max(-adv * ratio, -adv * ratio.clamp(0.8, 1.2)).mean()

    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    before = float(loss())
    for _ in range(5):
        opt.zero_grad()
        loss().backward()
        opt.step()
    assert float(loss()) < before - 1e-3


def test_short_training_run_learns_and_resumes(tmp_path) -> None:
    """A few PPO iterations on walk lengthen the episodes; --resume continues the sample count."""
    out = tmp_path / "walk"
    args = Args(task="walk", out=str(out), samples=16 * 32 * 24, n_envs=16, n_steps=32, lr=3e-4,
                hidden=(64, 64), checkpoint_minutes=1e9)
    train(args, progress=False)
    rows = list(csv.DictReader(open(out / "log.csv")))
    assert len(rows) == 24
    first = np.mean([float(r["episode_length"]) for r in rows[2:6]])
    last = np.mean([float(r["episode_length"]) for r in rows[-4:]])
    assert last > first + 3, (first, last)
    assert (out / "curve.png").stat().st_size > 1000 and load_net(out / "policy.pt").obs_size == 52
    args.samples += 16 * 32 * 2
    args.resume = True
    train(args, progress=False)
    rows = list(csv.DictReader(open(out / "log.csv")))
    assert [int(r["iteration"]) for r in rows[-2:]] == [25, 26]
    assert int(rows[-1]["samples"]) == args.samples


@pytest.mark.parametrize("env_id", ["scenesit/Walk-v0", "scenesit/LeftTurn-v0", "scenesit/RightTurn-v0",
                                    "scenesit/Stop-v0", "scenesit/StepBack-v0"])
def test_gymnasium_checker(env_id: str) -> None:
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    import scenesit.control  # noqa: F401  (registers the ids)
    env = gymnasium.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    obs2, _ = env.reset(seed=3)
    np.testing.assert_array_equal(obs, obs2)
    _, reward, term, trunc, info = env.step(env.action_space.sample())
    assert np.isfinite(reward) and any(k.startswith("reward/") for k in info)
    env.close()


def test_gymnasium_sit_checker() -> None:
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    import scenesit.control  # noqa: F401
    env = gymnasium.make("scenesit/Sit-v0", chairs=1)
    assert env.observation_space.shape == (57,)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_checkpoint_selection_keeps_the_best_scoring_weights(tmp_path) -> None:
    """With an evaluate function, the start and every checkpoint are scored; best.pt holds the best."""
    out = tmp_path / "walk"
    scores = iter([0.2, 0.7, 0.4, 0.1])
    seen: list[torch.Tensor] = []

    def evaluate(net: ActorCritic) -> float:
        seen.append(torch.cat([p.detach().flatten() for p in net.actor.parameters()]).clone())
        return next(scores)

    args = Args(task="walk", out=str(out), samples=16 * 8 * 3, n_envs=16, n_steps=8, hidden=(32, 32),
                checkpoint_minutes=0.0)
    train(args, progress=False, evaluate=evaluate)
    rows = list(csv.DictReader(open(out / "evals.csv")))
    assert [float(r["score"]) for r in rows] == [0.2, 0.7, 0.4, 0.1]
    assert [int(r["samples"]) for r in rows] == [0, 128, 256, 384]
    best = torch.load(out / "best.pt", weights_only=False)
    assert best["samples"] == 128 and best["score"] == 0.7
    best_net = load_net(out / "best.pt")
    np.testing.assert_array_equal(torch.cat([p.flatten() for p in best_net.actor.parameters()]).detach(), seen[1])
    assert not torch.equal(seen[1], seen[-1])  # the last weights differ from the selected ones
    assert torch.load(out / "checkpoint.pt", weights_only=False)["best_score"] == 0.7


def test_critic_warmup_holds_the_actor_and_learned_std_starts_at_action_std(tmp_path) -> None:
    """During ``critic_warmup`` iterations only the critic moves; a fine-tuning run, its spread learned or
    fixed, starts from its own ``action_std``, not the loaded one."""
    first = tmp_path / "first"
    train(Args(task="walk", out=str(first), samples=16 * 8, n_envs=16, n_steps=8, hidden=(32, 32),
               checkpoint_minutes=1e9), progress=False)
    start = load_net(first / "policy.pt")
    out = tmp_path / "warm"
    train(Args(task="walk", out=str(out), samples=16 * 8 * 3, n_envs=16, n_steps=8, hidden=(32, 32),
               init_from=str(first / "policy.pt"), critic_warmup=3, learn_std=True, action_std=0.08,
               checkpoint_minutes=1e9), progress=False)
    net = load_net(out / "policy.pt")
    for a, b in zip(start.actor.parameters(), net.actor.parameters()):
        torch.testing.assert_close(a, b)
    assert any(not torch.equal(a, b) for a, b in zip(start.critic.parameters(), net.critic.parameters()))
    np.testing.assert_allclose(net.log_std.exp().numpy(), 0.08, rtol=1e-6)
    fixed = tmp_path / "fixed"   # a fixed spread too: the run's own, not the loaded 0.05
    train(Args(task="walk", out=str(fixed), samples=16 * 8, n_envs=16, n_steps=8, hidden=(32, 32),
               init_from=str(first / "policy.pt"), action_std=0.025, checkpoint_minutes=1e9), progress=False)
    np.testing.assert_allclose(load_net(fixed / "policy.pt").log_std.exp().numpy(), 0.025, rtol=1e-6)
