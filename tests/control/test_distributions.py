"""Action distributions against hand-computed log-probabilities and entropies."""
from __future__ import annotations

import math

import torch

from scenesit.control.distributions import DiagGaussian, Hybrid
from scenesit.control.policy import HybridActorCritic, load_net, save_net


def test_diag_gaussian_by_hand() -> None:
    d = DiagGaussian(torch.tensor([[0.0, 1.0]]), torch.log(torch.tensor([1.0, 2.0])))
    a = torch.tensor([[1.0, 1.0]])
    # N(1; 0, 1) * N(1; 1, 2): -0.5 - 0.5 log 2pi  +  (-log 2 - 0.5 log 2pi)
    expected = -0.5 - math.log(2.0) - math.log(2 * math.pi)
    assert abs(float(d.log_prob(a)[0]) - expected) < 1e-6
    assert abs(float(d.entropy()[0]) - (1.0 + math.log(2 * math.pi) + math.log(2.0))) < 1e-6


def test_hybrid_log_prob_and_entropy_by_hand() -> None:
    # p = softmax([log 0.5, log 0.25, log 0.125, log 0.125]) = [0.5, 0.25, 0.125, 0.125]
    logits = torch.log(torch.tensor([[0.5, 0.25, 0.125, 0.125]]))
    d = Hybrid(logits, torch.tensor([[0.0, 0.0]]), torch.zeros(2), uses_param=0)
    walk = torch.tensor([[0.0, 1.0, -1.0]])        # walk, target (1, -1): N(1)N(-1) = exp(-1) / 2pi
    turn = torch.tensor([[2.0, 1.0, -1.0]])        # a turn ignores the target
    assert abs(float(d.log_prob(walk)[0]) - (math.log(0.5) - 1.0 - math.log(2 * math.pi))) < 1e-6
    assert abs(float(d.log_prob(turn)[0]) - math.log(0.125)) < 1e-6
    h_cat = -(0.5 * math.log(0.5) + 0.25 * math.log(0.25) + 2 * 0.125 * math.log(0.125))
    h_gauss = 1.0 + math.log(2 * math.pi)          # two unit Gaussians
    assert abs(float(d.entropy()[0]) - (h_cat + 0.5 * h_gauss)) < 1e-6


def test_hybrid_samples_follow_the_probabilities() -> None:
    torch.manual_seed(0)
    logits = torch.log(torch.tensor([[0.7, 0.1, 0.1, 0.1]])).expand(20000, 4)
    d = Hybrid(logits, torch.zeros(20000, 2), torch.zeros(2))
    a = d.sample()
    assert a.shape == (20000, 3)
    share = float((a[:, 0] == 0).float().mean())
    assert abs(share - 0.7) < 0.02
    assert torch.equal(d.mode[:, 0], torch.zeros(20000))


def test_hybrid_network_saves_and_loads(tmp_path) -> None:
    net = HybridActorCritic(57, 4, (16, 16))
    obs = torch.randn(5, 57)
    save_net(net, tmp_path / "meta.pt", name="meta")
    back = load_net(tmp_path / "meta.pt")
    a = torch.tensor([[1.0, 0.3, -0.2]] * 5)
    assert torch.allclose(back.distribution(obs).log_prob(a), net.distribution(obs).log_prob(a))
