"""missions package."""

__all__: list[str] = []
