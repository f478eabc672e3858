"""Type hints of polypack's Rust extension."""

__version__: str

def execute(args: list[str]) -> tuple[int, str, str]:
    """Runs ``host ARGS...`` in-process: (exit code, stdout, stderr)."""
