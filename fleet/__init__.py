"""fleet package."""

__all__: list[str] = []
