"""Policies: observation normaliser, MLP actor-critic with a Gaussian head, saving and loading.

The paper's subtask policy is an MLP with a fixed diagonal Gaussian; ours is the same shape with
wider layers by default (``hidden``), ELU activations, and a separate critic of the same shape. The
Gaussian's standard deviation is fixed (``log_std`` a buffer, not learned). A shipped policy is a
``<name>.pt`` (weights, normaliser, shapes) with a ``<name>.json`` metadata file beside it in
``scenesit/policies/``; ``load_policy(name)`` returns it ready to act.
"""
from __future__ import annotations

import json
import math
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from scenesit.control.distributions import DiagGaussian, Hybrid
from scenesit.errors import InputError

POLICIES_DIR = Path(__file__).resolve().parent.parent / "policies"
"""Where shipped weights live (package data)."""


class RunningNorm(nn.Module):
    """Running mean and variance of observations (batched Chan update); ``forward`` normalises and clips.

    Args:
        size: observation size.
        clip: normalised values are clipped to +- this.
    """

    def __init__(self, size: int, clip: float = 5.0) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(size, dtype=torch.float64))
        self.register_buffer("var", torch.ones(size, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(1e-4, dtype=torch.float64))
        self.clip = clip

    def update(self, x: np.ndarray) -> None:
        """Fold a batch (b, size) into the running statistics."""
        x = torch.as_tensor(x, dtype=torch.float64)
        b_mean, b_var, b = x.mean(0), x.var(0, unbiased=False), x.shape[0]
        delta, total = b_mean - self.mean, self.count + b
        self.mean += delta * b / total
        self.var.copy_((self.var * self.count + b_var * b + delta**2 * self.count * b / total) / total)
        self.count.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        std = torch.sqrt(self.var + 1e-8).to(x.dtype)
        return torch.clamp((x - self.mean.to(x.dtype)) / std, -self.clip, self.clip)


def mlp(sizes: list[int]) -> nn.Sequential:
    """Linear layers of ``sizes`` with ELU between them (none after the last)."""
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-2], sizes[1:-1]):
        layers += [nn.Linear(a, b), nn.ELU()]
    layers.append(nn.Linear(sizes[-2], sizes[-1]))
    return nn.Sequential(*layers)


class ActorCritic(nn.Module):
    """Gaussian actor with a fixed diagonal standard deviation, and a critic, on normalised observations.

    Args:
        obs_size: observation size.
        act_size: action size.
        hidden: hidden layer widths (both networks).
        action_std: the (initial) standard deviation of every action dimension.
        learn_std: learn a state-independent log standard deviation instead of keeping it fixed.
    """

    def __init__(self, obs_size: int, act_size: int, hidden: tuple[int, ...] = (256, 256),
                 action_std: float = 0.1, learn_std: bool = False) -> None:
        super().__init__()
        self.obs_size, self.act_size, self.hidden = obs_size, act_size, tuple(hidden)
        self.norm = RunningNorm(obs_size)
        self.actor = mlp([obs_size, *hidden, act_size])
        self.critic = mlp([obs_size, *hidden, 1])
        with torch.no_grad():  # start near the reference: small residuals
            self.actor[-1].weight.mul_(0.01)
            self.actor[-1].bias.zero_()
        log_std = torch.full((act_size,), math.log(action_std))
        if learn_std:
            self.log_std = nn.Parameter(log_std)
        else:
            self.register_buffer("log_std", log_std)

    def distribution(self, obs: torch.Tensor) -> DiagGaussian:
        """The action distribution at raw observations (b, obs_size)."""
        return DiagGaussian(self.actor(self.norm(obs)), self.log_std)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """(b,) state values at raw observations."""
        return self.critic(self.norm(obs)).squeeze(-1)

    @torch.no_grad()
    def act(self, obs: np.ndarray, *, deterministic: bool = True) -> np.ndarray:
        """(b, act_size) actions for raw observations (b, obs_size): the mean, or a sample. Wider
        observations are read up to ``obs_size`` (a network trained before a feature was appended: the
        paper's 50-d turn state of the 54-d one, ``tasks.turn``)."""
        d = self.distribution(torch.as_tensor(np.asarray(obs)[..., :self.obs_size], dtype=torch.float32))
        return (d.mode if deterministic else d.sample()).numpy().astype(np.float64)

    def mirrored(self, obs_map: tuple[np.ndarray, np.ndarray], act_map: tuple[np.ndarray, np.ndarray]) -> "ActorCritic":
        """The same network for the mirror world: ``mirrored.act(o) == M_a(self.act(M_o(o)))`` exactly, with
        ``M_o``, ``M_a`` the signed permutations ``(perm, sign)``: ``M(v)[perm] = sign * v``
        (``features.mirror_map``; each its own inverse). A left turn's network becomes the right turn's."""
        (po, so), (pa, sa) = obs_map, act_map
        out = ActorCritic(self.obs_size, self.act_size, self.hidden)
        state = {k: v.clone() for k, v in self.state_dict().items()}
        # norm(M_o o) = M_o norm'(o) with mean'[perm] = sign * mean, var'[perm] = var: so W' = W M_o
        state["norm.mean"][po] = torch.as_tensor(so) * self.norm.mean
        state["norm.var"][po] = self.norm.var.clone()
        m_o = torch.zeros(self.obs_size, self.obs_size)
        m_o[po, np.arange(self.obs_size)] = torch.as_tensor(so, dtype=torch.float32)
        m_a = torch.zeros(self.act_size, self.act_size)
        m_a[pa, np.arange(self.act_size)] = torch.as_tensor(sa, dtype=torch.float32)
        for net in ("actor", "critic"):
            state[f"{net}.0.weight"] = state[f"{net}.0.weight"] @ m_o
        last = f"actor.{len(self.actor) - 1}"
        state[f"{last}.weight"] = m_a @ state[f"{last}.weight"]
        state[f"{last}.bias"] = m_a @ state[f"{last}.bias"]
        state["log_std"] = state["log_std"][pa]   # std'[perm] = std; the permutation is its own inverse
        out.load_state_dict(state)
        return out

    def load_fewer_inputs(self, other: "ActorCritic") -> None:
        """Take ``other``'s weights, trained on the first ``other.obs_size`` of this network's inputs (a
        feature appended since): its outputs stay exactly as they were, the new inputs' first-layer weights
        start at zero and their normaliser at mean 0, variance 1."""
        k = other.obs_size
        if k > self.obs_size or (other.act_size, other.hidden) != (self.act_size, self.hidden):
            raise ValueError(f"cannot load a {k}-input network into a {self.obs_size}-input one")
        state = self.state_dict()
        for name, value in other.state_dict().items():
            if name in ("norm.mean", "norm.var") or name.endswith(".0.weight"):
                state[name] = state[name].clone()
                state[name][..., :k] = value
                if name.endswith(".0.weight"):
                    state[name][:, k:] = 0.0
            else:
                state[name] = value
        self.load_state_dict(state)


class HybridActorCritic(ActorCritic):
    """The meta controller's network: K choice logits and a 2-d Gaussian walk target, and a critic.

    Actions are (b, 3): [choice index, target x, target y] (``distributions.Hybrid``); the target's
    standard deviation is fixed, like the subtasks' (``action_std``, metres).
    """

    def __init__(self, obs_size: int, n_choices: int, hidden: tuple[int, ...] = (256, 256),
                 action_std: float = 0.3, learn_std: bool = False, param_size: int = 2) -> None:
        super().__init__(obs_size, n_choices + param_size, hidden, action_std, learn_std)
        self.n_choices, self.param_size = n_choices, param_size
        self.log_std.data = self.log_std.data[:param_size].clone()

    def distribution(self, obs: torch.Tensor) -> Hybrid:
        """The hybrid action distribution at raw observations (b, obs_size)."""
        out = self.actor(self.norm(obs))
        return Hybrid(out[:, :self.n_choices], out[:, self.n_choices:], self.log_std)

    def load_fewer_choices(self, other: "HybridActorCritic", new_logit: float = -5.0) -> None:
        """Take ``other``'s weights, trained with the first ``other.n_choices`` of this network's choices
        (a subtask added since): the old choices and the target keep their outputs exactly, a new choice's
        logit starts at ``new_logit`` (about 1 % of the time at first among five even choices)."""
        k = other.n_choices
        if k > self.n_choices or other.param_size != self.param_size:
            raise ValueError(f"cannot load {k} choices into {self.n_choices}")
        state = {n: v for n, v in other.state_dict().items() if not n.startswith(f"actor.{len(self.actor) - 1}.")}
        self.load_state_dict(state, strict=False)
        last, src = self.actor[-1], other.actor[-1]
        rows = list(range(k)) + list(range(self.n_choices, self.n_choices + self.param_size))
        with torch.no_grad():
            last.weight[rows] = src.weight
            last.bias[rows] = src.bias
            last.weight[k:self.n_choices] = 0.0
            last.bias[k:self.n_choices] = new_logit


class SymmetricWalk(nn.Module):
    """A walk policy run as itself toward targets ahead and on its left, and reflected left <-> right
    (``ActorCritic.mirrored``) toward targets more than ``switch`` radians to its right.

    The stage-2 walk learned to turn toward targets on its left but hardly toward those behind it on its
    right (``benchmarks/bench_walk_turning.py``); its mirror turns right as it turns left. The walk clip is
    its own mirror half a gait cycle on (mean joint error 0.004 rad), and the walk's state carries no phase,
    so the mirrored network's residual applies to the same reference frame: switching needs no clock.

    Args:
        net: the walk network (52-d state: proprioception, then the goal [sin psi, cos psi]).
        switch: radians: targets at an azimuth psi below ``-switch`` get the mirrored network.
    """

    def __init__(self, net: ActorCritic, switch: float) -> None:
        super().__init__()
        from scenesit.control.features import PROPRIOCEPTION_SIZE, mirror_map
        self.base, self.switch, self.goal = net, float(switch), PROPRIOCEPTION_SIZE
        self.mirror = net.mirrored(mirror_map(net.obs_size), mirror_map(net.act_size))
        self.obs_size, self.act_size, self.hidden = net.obs_size, net.act_size, net.hidden

    def act(self, obs: np.ndarray, *, deterministic: bool = True) -> np.ndarray:
        """(b, act_size) actions for raw observations (b, obs_size), each from the network its target's side
        picks."""
        obs = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        out = self.base.act(obs, deterministic=deterministic)
        right = np.arctan2(obs[:, self.goal], obs[:, self.goal + 1]) < -self.switch
        if right.any():
            out[right] = self.mirror.act(obs[right], deterministic=deterministic)
        return out


@dataclass
class Policy:
    """A trained subtask policy and what it was trained as.

    Attributes:
        name: subtask name (walk, left-turn, right-turn, sit, ...).
        net: the actor-critic (a ``SymmetricWalk`` round one for a walk run mirrored toward its right).
        metadata: the JSON metadata (samples, wall time, machine, commit, figures).
    """

    name: str
    net: ActorCritic | SymmetricWalk
    metadata: dict

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(b, 21) deterministic residual actions for (b, obs_size) observations."""
        return self.net.act(np.atleast_2d(obs))


def save_net(net: ActorCritic, path: str | Path, *, name: str, extra: dict | None = None) -> None:
    """Write a network's weights and shapes to ``path`` (atomically)."""
    from scenesit.atomic import atomic_path
    payload = {"name": name, "obs_size": net.obs_size, "act_size": net.act_size, "hidden": list(net.hidden),
               "n_choices": getattr(net, "n_choices", 0), "state_dict": net.state_dict(), **(extra or {})}
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)


def load_net(path: str | Path) -> ActorCritic:
    """Read a network written by ``save_net``.

    Raises:
        InputError: missing or unreadable file.
    """
    try:
        payload = torch.load(Path(path), map_location="cpu", weights_only=False)
        if payload.get("n_choices"):
            k = int(payload["n_choices"])
            net = HybridActorCritic(payload["obs_size"], k, tuple(payload["hidden"]), param_size=payload["act_size"] - k)
        else:
            net = ActorCritic(payload["obs_size"], payload["act_size"], tuple(payload["hidden"]))
        net.load_state_dict(payload["state_dict"])
    except FileNotFoundError as exc:
        raise InputError(f"policy file not found: {path}") from exc
    except (KeyError, RuntimeError, EOFError, OSError, AttributeError, pickle.UnpicklingError) as exc:
        raise InputError(f"{path} is not a scenesit policy: {exc}") from exc
    net.eval()
    return net


def load_policy(name: str, directory: str | Path | None = None) -> Policy:
    """A shipped policy by name (``scenesit/policies/<name>.pt`` and its metadata JSON).

    A policy whose metadata has ``mirror_switch_deg`` (a walk) comes as a ``SymmetricWalk`` with that switch.

    Raises:
        InputError: no such policy (the message lists the shipped ones).
    """
    directory = Path(directory) if directory is not None else POLICIES_DIR
    path = directory / f"{name}.pt"
    if not path.is_file():
        shipped = sorted(p.stem for p in directory.glob("*.pt"))
        raise InputError(f"no shipped policy {name!r} in {directory}: have {', '.join(shipped) or 'none yet'}")
    metadata = _metadata(path.with_suffix(".json"))
    return Policy(name=name, net=as_shipped(load_net(path), metadata), metadata=metadata)


def as_shipped(net: ActorCritic, metadata: dict) -> ActorCritic | SymmetricWalk:
    """The network as its metadata says it runs: a ``SymmetricWalk`` with its ``mirror_switch_deg``, else as is."""
    if "mirror_switch_deg" in metadata:
        return SymmetricWalk(net, math.radians(float(metadata["mirror_switch_deg"])))
    return net


def _metadata(path: Path) -> dict:
    """A shipped policy's metadata JSON (empty when it has none)."""
    return json.loads(path.read_text()) if path.is_file() else {}


def meta_stand_ins(meta: str | Policy) -> dict[str, Policy]:
    """Subtask name -> the shipped policy a meta policy was trained over in place of that subtask's own (its
    metadata's ``policies``, e.g. ``{"sit": "sit-meta-goal"}``; empty for one trained over the shipped
    subtasks). Whatever runs that meta policy runs these with it: its choices are tuned to them.

    Args:
        meta: a shipped meta policy's name, or the loaded policy.
    """
    # by name, its metadata alone: the caller loads the meta network itself
    metadata = _metadata(POLICIES_DIR / f"{meta}.json") if isinstance(meta, str) else meta.metadata
    return {subtask: load_policy(shipped) for subtask, shipped in metadata.get("policies", {}).items()}


def with_stand_in_nets(meta: str, given: dict[str, ActorCritic] | None) -> dict[str, ActorCritic] | None:
    """``given`` (subtask name -> network, they win) over the networks of ``meta_stand_ins(meta)``; None when empty."""
    return {**{k: p.net for k, p in meta_stand_ins(meta).items()}, **(given or {})} or None


def load_policy_file(subtask: str, path: str | Path) -> Policy:
    """A subtask policy from a weights file, to run in place of the shipped one (``scenesit train``'s
    ``policy.pt`` or ``best.pt``, or a shipped ``.pt``, run as its metadata JSON beside it says). Its sizes are
    checked against the subtask's (its task's state, or the paper's state that one appends to), so a network of
    another subtask is refused here rather than failing mid-simulation.

    Raises:
        InputError: unknown subtask, missing or unreadable file, or sizes other than the subtask's.
    """
    from scenesit.control.meta import SUBTASKS
    from scenesit.control.tasks import TASKS

    if subtask not in SUBTASKS:
        raise InputError(f"unknown subtask {subtask!r}: expected one of {', '.join(SUBTASKS)}")
    net, shipped = load_net(path), load_policy(subtask).net
    task = TASKS[subtask]
    sizes = sorted({task.obs_size, task.paper_obs_size or task.obs_size})
    if net.obs_size not in sizes or net.act_size != shipped.act_size:
        raise InputError(f"{path} is not a {subtask} policy: it reads {net.obs_size} numbers and gives "
                         f"{net.act_size}, a {subtask} policy {' or '.join(map(str, sizes))} and {shipped.act_size}")
    metadata = {**_metadata(Path(path).with_suffix(".json")), "subtask": subtask, "file": str(path)}
    return Policy(name=subtask, net=as_shipped(net, metadata), metadata=metadata)
