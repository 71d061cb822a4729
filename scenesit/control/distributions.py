"""Action distributions PPO samples from: a diagonal Gaussian, and the meta controller's hybrid.

Every distribution here works on batches and returns per-sample values: ``log_prob(a)`` and
``entropy()`` are (b,), so one PPO loop serves both. Actions are float tensors (b, d).

Hybrid (meta controller): ``a = [k, x, y]`` with ``k`` a categorical choice among K subtasks (stored as
a float index) and ``(x, y)`` a 2-d Gaussian walk target used only when ``k`` is the walk subtask.
``log_prob(a) = log p(k) + [k == walk] * log N(x, y)``: the target's density counts only where it
acts, so a turn or sit decision is not credited or blamed for a target nobody walked to. The
entropy is the categorical's plus the Gaussian's weighted by ``p(walk)`` (the expected entropy of
what is actually sampled).
"""
from __future__ import annotations

import math

import torch

_LOG_2PI = math.log(2 * math.pi)


class DiagGaussian:
    """Independent Gaussians per action dimension.

    Args:
        mean: (b, d) means.
        log_std: (d,) or (b, d) log standard deviations.
    """

    def __init__(self, mean: torch.Tensor, log_std: torch.Tensor) -> None:
        self.mean = mean
        self.log_std = log_std.expand_as(mean)

    def sample(self) -> torch.Tensor:
        """(b, d) a sample."""
        return self.mean + self.log_std.exp() * torch.randn_like(self.mean)

    @property
    def mode(self) -> torch.Tensor:
        """(b, d) the most likely action (the mean)."""
        return self.mean

    def log_prob(self, action: torch.Tensor) -> torch.Tensor:
        """(b,) log density of (b, d) actions."""
        z = (action - self.mean) / self.log_std.exp()
        return (-0.5 * z * z - self.log_std - 0.5 * _LOG_2PI).sum(-1)

    def entropy(self) -> torch.Tensor:
        """(b,) entropy."""
        return (self.log_std + 0.5 * (1.0 + _LOG_2PI)).sum(-1)


class Hybrid:
    """A categorical choice and a Gaussian parameter used by one of the choices.

    Args:
        logits: (b, K) unnormalised log probabilities of the choices.
        mean: (b, p) Gaussian means of the parameter.
        log_std: (p,) or (b, p) its log standard deviations.
        uses_param: index of the choice that uses the parameter (walk).
    """

    def __init__(self, logits: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor, uses_param: int = 0) -> None:
        self.log_p = torch.log_softmax(logits, dim=-1)
        self.gauss = DiagGaussian(mean, log_std)
        self.uses_param = uses_param

    def sample(self) -> torch.Tensor:
        """(b, 1 + p): [k, parameter...]."""
        k = torch.multinomial(self.log_p.exp(), 1).to(self.gauss.mean.dtype)
        return torch.cat([k, self.gauss.sample()], dim=-1)

    @property
    def mode(self) -> torch.Tensor:
        """(b, 1 + p): the most likely choice and the parameter's mean."""
        return torch.cat([self.log_p.argmax(-1, keepdim=True).to(self.gauss.mean.dtype), self.gauss.mean], dim=-1)

    def log_prob(self, action: torch.Tensor) -> torch.Tensor:
        """(b,) log probability of (b, 1 + p) actions (see the module docstring)."""
        k = action[:, 0].long()
        lp = self.log_p.gather(-1, k[:, None]).squeeze(-1)
        return lp + (k == self.uses_param).to(lp.dtype) * self.gauss.log_prob(action[:, 1:])

    def entropy(self) -> torch.Tensor:
        """(b,) categorical entropy plus the parameter's entropy weighted by the chance it is used."""
        p = self.log_p.exp()
        return -(p * self.log_p).sum(-1) + p[:, self.uses_param] * self.gauss.entropy()
