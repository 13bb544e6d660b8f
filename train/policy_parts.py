"""The actor of an SB3 PPO ``ActorCriticPolicy``: its parameters and its mean action.

One definition for everything that trains the actor apart from PPO's own loss: behaviour
cloning (``train.bc``), the cloning term between PPO updates and the frozen-actor warm-up
(``train.sb3.callbacks``).
"""

from __future__ import annotations

from typing import Any

import torch

__all__ = ["actor_parameters", "mean_action"]


def actor_parameters(policy: Any, with_log_std: bool = False) -> list[torch.nn.Parameter]:
    """The policy network, the action head (and the state-independent log std)."""
    params = list(policy.mlp_extractor.policy_net.parameters())
    params += list(policy.action_net.parameters())
    params += list(policy.pi_features_extractor.parameters())
    if with_log_std and isinstance(getattr(policy, "log_std", None), torch.nn.Parameter):
        params.append(policy.log_std)
    return params


def mean_action(policy: Any, obs: torch.Tensor) -> torch.Tensor:
    """The Gaussian's mean for a batch of (already normalised) observations."""
    features = policy.extract_features(obs, policy.pi_features_extractor)
    return policy.action_net(policy.mlp_extractor.forward_actor(features))
