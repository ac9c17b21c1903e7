"""Shared pydantic base for every config model."""

from pydantic import BaseModel, ConfigDict


class Model(BaseModel):
    """Strict, immutable config model: unknown keys are errors, values are validated."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)
