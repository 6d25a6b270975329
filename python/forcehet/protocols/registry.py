"""The registry of protocols: every function that makes a packing for the study, by name, and
``remake`` for all of them.

A protocol is registered with ``@protocol("name")``. The decorator records the call's
arguments, as plain values, in ``result.params["arguments"]`` (the seed as the int that was
used, a Model as its fields, no progress callback), so that ``remake(result.params)`` makes
the same packing again bit for bit, whatever the protocol.
"""

from __future__ import annotations

import functools
import inspect

from forcehet.system.model import Model

#: name -> protocol function, in the order of registration.
PROTOCOLS: dict = {}

#: Arguments that steer a run without defining its result.
_NOT_STORED = ("progress", "progress_every")


def _plain(value):
    if isinstance(value, Model):
        return {"model": dict(vars(value))}
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def protocol(name: str):
    """Register the decorated function as protocol `name` (see the module docstring)."""

    def register(fn):
        signature = inspect.signature(fn)

        @functools.wraps(fn)
        def run(*args, **kwargs):
            result = fn(*args, **kwargs)
            bound = signature.bind(*args, **kwargs)
            arguments = {}
            for key, value in bound.arguments.items():
                kind = signature.parameters[key].kind
                if kind is inspect.Parameter.VAR_KEYWORD:
                    arguments.update(
                        {k: _plain(v) for k, v in value.items() if k not in _NOT_STORED}
                    )
                elif key not in _NOT_STORED:
                    arguments[key] = _plain(value)
            if "seed" in arguments:
                arguments["seed"] = result.params.get("seed", arguments["seed"])
            result.params["arguments"] = arguments
            result.params["protocol"] = name
            return result

        if name in PROTOCOLS:
            raise ValueError(f"protocol {name!r} registered twice")
        PROTOCOLS[name] = run
        return run

    return register


def _unplain(value):
    if isinstance(value, dict) and set(value) == {"model"} and isinstance(value["model"], dict):
        return Model(**value["model"])
    return value


def remake(params: dict):
    """Run again the protocol that made a result, from its ``params`` (ProtocolResult.params,
    or the protocol parameters a store record keeps): the same packing, bit for bit."""
    name = params.get("protocol")
    if name not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {sorted(PROTOCOLS)}, got {name!r}")
    if "arguments" not in params:
        raise ValueError("params: no 'arguments' (made by a forcehet older than the registry)")
    arguments = {key: _unplain(value) for key, value in params["arguments"].items()}
    return PROTOCOLS[name](**arguments)
