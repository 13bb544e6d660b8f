"""The stable-baselines3 backend of ``python -m train`` (the default)."""
