"""cdpr_monitor: certify which cables of a cable-driven parallel robot are taut."""

__version__ = "0.1.0"
