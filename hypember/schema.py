"""The schema of config.yaml (`config.schema.yaml` beside this file): the one source of every limit.

The config is validated against the whole schema before any job starts; an agent validates its
hyperparameters against the schema's `agent` definition and a network its spec against `net`,
so a limit is written once. An error names the key it is about.
"""
from __future__ import annotations

import functools
import math
import numbers
from pathlib import Path

import yaml

SCHEMA = Path(__file__).with_name("config.schema.yaml")


@functools.cache
def _validator(definition: str | None):
    """The validator of the whole schema, or of one of its `$defs` (built once)."""
    import jsonschema

    schema = yaml.safe_load(SCHEMA.read_text())
    if definition is not None:
        schema = {"$defs": schema["$defs"], "$ref": f"#/$defs/{definition}"}
    checker = jsonschema.Draft202012Validator.TYPE_CHECKER.redefine_many({
        # a count is an int (JSON Schema would take 256.0), a number is finite (no .nan or .inf)
        "integer": lambda _, v: isinstance(v, int) and not isinstance(v, bool),
        "number": lambda _, v: (isinstance(v, numbers.Real) and not isinstance(v, bool)
                                and math.isfinite(v)),
    })
    cls = jsonschema.validators.extend(jsonschema.Draft202012Validator, type_checker=checker)
    return cls(schema)


def errors(instance, definition: str | None = None, where: str = "") -> list[str]:
    """Every violation of the schema (or of `$defs/<definition>`) as "'key': message", the key
    prefixed by `where` (the instance's own key in a larger document)."""
    messages = []
    found = _validator(definition).iter_errors(instance)
    for error in sorted(found, key=lambda e: list(e.absolute_path)):
        # if/then and allOf errors are vague at the top; the deepest sub-error names the real key
        leaf = error
        while leaf.context:
            leaf = max(leaf.context, key=lambda e: len(e.absolute_path))
        key = ".".join([where] * bool(where) + [str(p) for p in leaf.absolute_path]) or "<top level>"
        absent = leaf.validator == "not" and leaf.validator_value == {}
        message = "not a key of this kind (family or network type)" if absent else leaf.message
        if leaf.validator == "type" and isinstance(leaf.instance, str) and len(leaf.absolute_path) > 1:
            message += (" (Snakemake reads a nested --config value as a string: set it in "
                        "config.yaml or in a file given with --configfile)")
        messages.append(f"'{key}': {message}")
    return messages
