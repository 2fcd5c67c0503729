"""HypEMBER reproduction. Importing the package registers the built-in environments' gymnasium ids.

The environments report their own time limit as ``truncated``; gymnasium's TimeLimit is not added.
"""

__version__ = "0.1.0"

from hypember import envs as _envs  # noqa: E402

for _name, _path in _envs.BUILTIN.items():
    _envs.register(_name, _path)
