"""Which parameters of a model to estimate: names, comma-separated text and group keywords."""

from __future__ import annotations

from rovo.identification.errors import IdentificationError


def resolve_params(model, params) -> tuple[str, ...]:
    """Names of the parameters to estimate from ``params`` (names, comma-separated text or group keywords).

    Keywords are the model's ``parameter_groups``: ``all`` (every
    parameter), ``base`` (for a URDF model the ten inertial parameters of
    every link plus viscous friction, otherwise every parameter; with Coulomb
    friction and offsets added, :mod:`rovo.models.friction_offset`, those
    too), ``payload`` (a URDF model's payload parameters), ``coulomb`` and
    ``offset`` (the added ones).

    Raises
    ------
    IdentificationError
        For an unknown or repeated name; the message lists the model's parameters.
    """
    if not model.has_regressor:
        raise IdentificationError(f"model {model.name!r} has no regressor (Property 5) to identify with")
    if isinstance(params, str):
        params = [p.strip() for p in params.split(",") if p.strip()]
    params = list(params or [])
    if not params:
        raise IdentificationError(f"params: give at least one parameter of {model.name!r}: {', '.join(model.param_names)}")
    groups = model.parameter_groups
    out: list[str] = []
    names = tuple(model.param_names)
    for p in params:
        chosen = groups.get(p, (p,))
        for c in chosen:
            if c not in names:
                keys = ", ".join(sorted(groups))
                raise IdentificationError(
                    f"params: unknown parameter {c!r} of {model.name!r}; its parameters are {', '.join(names)} "
                    f"(or the groups {keys})")
            if c in out:
                raise IdentificationError(f"params: {c!r} is given twice")
            out.append(c)
    return tuple(out)
