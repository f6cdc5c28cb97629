"""The viser dashboard (being written)."""


def serve(*, host: str = "127.0.0.1", port: int = 8080) -> int:
    """Start the dashboard (placeholder until the dashboard lands)."""
    raise SystemExit("the dashboard is not built yet")
