"""Agents: the ``Agent`` protocol, the built-in and scripted agents, PPO hyperparameters.

Importing ``agents`` is light (NumPy + Gymnasium): SB3/torch are imported only when a PPO
checkpoint is loaded, and env-specific agents live in their own modules, imported on demand
by :func:`agents.policies.available_agents`. The train/eval command-line plumbing lives in
``run_tools``.
"""

from agents.policies import Agent, available_agents, make_agent, register_agent

__all__ = ["Agent", "available_agents", "make_agent", "register_agent"]
