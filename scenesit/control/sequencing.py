"""Which trained policy runs a subtask, given the subtask before it (policy sequencing).

Each subtask has a stage-1 policy (``<name>-stage1``, trained from its clip's first frame, i.e. from
standing) and a fine-tuned one (``<name>``, trained from end states of the subtasks in ``FOLLOWS``).
A subtask runs its fine-tuned policy after one of those, else its stage-1 policy: a turn after
``stop`` starts from a standstill, as its clip does. Walk has one policy (stage 2, ``walk``), whatever
came before.
"""
from __future__ import annotations

from scenesit.control.policy import Policy, load_policy
from scenesit.errors import InputError

FOLLOWS: dict[str, tuple[str, ...]] = {"left-turn": ("walk",), "right-turn": ("walk",),
                                       "sit": ("left-turn", "right-turn", "step-back"), "stop": ("walk",),
                                       "step-back": ("left-turn", "right-turn")}
"""Subtask -> the subtasks whose end states its fine-tuned policy trained from; and sit after step-back,
whose end state is a turn's, 0.3 m further back: after it, in 37 Easy trials that stepped back, the
fine-tuned sit seated 30 %, the stage-1 sit (trained only from its clip's start) 8 %."""


def policy_name(subtask: str, previous: str | None) -> str:
    """The policy name that runs ``subtask`` after ``previous`` (None or "" at the start)."""
    if subtask == "walk" or previous in FOLLOWS.get(subtask, ()):
        return subtask
    return f"{subtask}-stage1"


def shipped_policy(name: str) -> Policy:
    """The shipped policy ``name`` (``policy_name``'s answer), or the subtask's other one when it is not
    shipped (a fine-tuned policy stands in for stage 1 and the other way round).

    Raises:
        InputError: neither is shipped (the message lists what is).
    """
    subtask = name.removesuffix("-stage1")
    names = [name, subtask if name != subtask else f"{subtask}-stage1"]
    try:
        return load_policy(names[0])
    except InputError:
        try:
            return load_policy(names[1])
        except InputError as exc:
            raise InputError(f"no trained {subtask} policy is shipped yet ({exc})") from exc
