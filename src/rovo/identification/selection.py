"""Which parameters of a model to estimate: names, comma-separated text and group keywords."""

from __future__ import annotations

from .errors import IdentificationError


def _param_groups(model) -> dict[str, list[str]]:
    if hasattr(model, "offset_names"):  # Coulomb friction and offsets added (rovo.models.friction_offset)
        groups = _param_groups(model.nominal)
        added = list(model.coulomb_names) + list(model.offset_names)
        groups.update(all=list(model.param_names), base=groups["base"] + [n for n in added if n not in groups["base"]],
                      coulomb=list(model.coulomb_names), offset=list(model.offset_names))
        return groups
    names = list(model.param_names)
    groups = {"all": names}
    if any(n.startswith("payload.") for n in names):  # a URDF model
        dyn = [n for n in names if not n.startswith("payload.") and not n.endswith((".coulomb", ".armature"))]
        groups["base"] = dyn
        groups["payload"] = [n for n in names if n.startswith("payload.")]
    else:
        groups["base"] = names
    return groups


def resolve_params(model, params) -> tuple[str, ...]:
    """Names of the parameters to estimate from ``params`` (names, comma-separated text or group keywords).

    Keywords: ``all`` (every parameter), ``base`` (for a URDF model the ten
    inertial parameters of every link plus viscous friction, otherwise every
    parameter; with Coulomb friction and offsets added,
    :mod:`rovo.models.friction_offset`, those too), ``payload`` (a URDF
    model's payload parameters), ``coulomb`` and ``offset`` (the added ones).

    Raises
    ------
    IdentificationError
        For an unknown or repeated name; the message lists the model's parameters.
    """
    if not hasattr(model, "regressor") or not hasattr(model, "param_names"):
        raise IdentificationError(f"model {getattr(model, 'name', model)!r} has no regressor (Property 5) to identify with")
    if isinstance(params, str):
        params = [p.strip() for p in params.split(",") if p.strip()]
    params = list(params or [])
    if not params:
        raise IdentificationError(f"params: give at least one parameter of {model.name!r}: {', '.join(model.param_names)}")
    groups = _param_groups(model)
    out: list[str] = []
    names = tuple(model.param_names)
    for p in params:
        chosen = groups.get(p, [p])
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
