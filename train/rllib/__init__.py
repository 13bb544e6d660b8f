"""The Ray RLlib backend of ``python -m train --backend rllib`` (the ``distributed`` extra)."""
