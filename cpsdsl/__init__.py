"""cpsdsl: creative problem solving by behaviour babbling, as a scenario language and tool."""

__version__ = "0.1.0"
