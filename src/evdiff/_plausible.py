"""Plausible ranges of input values, one mechanism for every settings model evdiff reads
(the vehicle file's sections, its controllers' settings, a sensor set, an estimator's
settings).

A field's *physical* bound (a mass > 0, a share in [0, 1]) is pydantic's own (``gt``,
``ge``, ``le``) and always holds. Its *plausible* range, declared with
``json_schema_extra=plausible(lo, hi)`` next to the reason for it, holds on top: a value
outside it is refused, naming the range, unless the model is validated with the context
``{"allow_implausible": True}``, which a file asks for with ``allow_implausible: true``
at its top level (docs/vehicle-files.md section 7). The context may carry
``"implausible_hint"``: how the user of that input says "I mean it"; by default the
vehicle file's override.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, ValidationInfo, field_validator

IMPLAUSIBLE_HINT = ("set allow_implausible: true at the top of the vehicle file (or --vehicle-set "
                    "allow_implausible=true) if you mean it")


def plausible(lo: float, hi: float) -> dict:
    """The plausible range [lo, hi] of a field, as its ``json_schema_extra``."""
    return {"plausible": (lo, hi)}


def allowed(info: ValidationInfo) -> bool:
    """Whether the validation context lets values outside the plausible ranges through."""
    return bool((info.context or {}).get("allow_implausible"))


class CheckedModel(BaseModel):
    """A settings model: no unknown keys, frozen, finite numbers only, and each field with
    a plausible range (:func:`plausible`) inside it unless the context allows otherwise."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="after")
    @classmethod
    def _in_plausible_range(cls, value, info: ValidationInfo):
        field = cls.model_fields.get(info.field_name)
        extra = field.json_schema_extra if field is not None else None
        if not isinstance(extra, dict) or "plausible" not in extra or allowed(info):
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            lo, hi = extra["plausible"]
            if not lo <= value <= hi:
                hint = (info.context or {}).get("implausible_hint", IMPLAUSIBLE_HINT)
                raise ValueError(f"outside the plausible range [{lo:g}, {hi:g}] ({hint})")
        return value
