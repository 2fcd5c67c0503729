"""HypEMBER reproduction. Importing the package registers the two gymnasium environments.

The environments report their own time limit as ``truncated``; gymnasium's TimeLimit is not added.
"""

import gymnasium as gym

__version__ = "0.1.0"

for _id, _entry in (("hypember/KS-v0", "hypember.envs.ks:KSEnv"),
                    ("hypember/DoubleGyre-v0", "hypember.envs.gyre:GyreEnv")):
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_entry, max_episode_steps=None)
