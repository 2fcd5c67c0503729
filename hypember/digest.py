"""A short stable hash of JSON-able data: a rule's params, a checkpoint's name, a cube's config_hash."""
from __future__ import annotations

import hashlib
import json


def digest(obj) -> str:
    """First 16 hex digits of the sha256 of the sorted-key JSON of `obj`."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:16]
